// Wall time of the hydrostatic step (HydrostaticStep::Advance) with an active,
// moving hull, per time step and per triangle, for the constrained elevation
// solvers: active set (subgrid refinement 4 and 1) and Uzawa (refinement 1).
//
// Case: the paper's semi-ellipsoid (L 6 m, B 0.8 m, H 0.6 m) at its floating
// draft (deck plane z_m = 0.325 m) over 3 m of water, boat-fixed frame, surge
// speed 3 m/s reached over ramp_time_s = 0.5 s, heave 0.02 m with period 1 s
// (the constrained set changes every step), open boundaries on all sides, a
// 24 m x 12 m rectangle centred on the hull, dt 0.02 s, theta 0.55. Meshes of
// about 5k, 20k and 80k triangles.
//
// Per configuration: 25 warm-up steps (not timed), then 50 timed steps. Only
// Advance is in the step time; hull sampling (SampleHullAt) is timed apart.
//
//   elevation_step_benchmark            full table (5k, 20k, 80k)
//   elevation_step_benchmark --quick    5k only, 10 timed steps (smoke test)
//
// Plain executable (not a ctest test); one thread.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "solver/model/case_config.h"
#include "solver/model/flow_case.h"

namespace {

using namespace rowflow;
using Clock = std::chrono::steady_clock;

constexpr double kXMin = -12.0, kXMax = 12.0;  // 24 m along x
constexpr double kYMin = -6.0, kYMax = 6.0;    // 12 m along y: aspect 2:1
constexpr double kDt = 0.02;
constexpr int kWarmupSteps = 25;

struct SolverConfig {
  std::string solver;  // contact.solver
  int refinement;      // hull.subgrid_refinement
};

// Triangle count of MakeRectangleMesh without refinement box: ny strips of
// 2 nx + 1 triangles, nx = round(Lx / s), ny = round(Ly / (s sqrt(3) / 2)).
long PredictTriangles(double spacing) {
  const long nx = std::max(2L, std::lround((kXMax - kXMin) / spacing));
  const long ny = std::max(2L, std::lround((kYMax - kYMin) / (spacing * std::sqrt(3.0) / 2.0)));
  return ny * (2 * nx + 1);
}

// Spacing (rounded to 0.1 mm) whose predicted count is closest to target.
double ChooseSpacing(long target) {
  const double s0 = std::sqrt((kXMax - kXMin) * (kYMax - kYMin) / (0.25 * std::sqrt(3.0) * target));
  double best = s0;
  long best_err = -1;
  for (int k = -200; k <= 200; ++k) {
    const double s = std::round((s0 * (1.0 + 0.0005 * k)) * 1e4) / 1e4;
    const long err = std::labs(PredictTriangles(s) - target);
    if (best_err < 0 || err < best_err) {
      best_err = err;
      best = s;
    }
  }
  return best;
}

std::string CaseToml(double spacing, const SolverConfig& sc, int total_steps) {
  return fmt::format(R"(name = "elevation_step_benchmark"
frame = "boat_fixed"

[mesh]
x_min_m = {}
x_max_m = {}
y_min_m = {}
y_max_m = {}
spacing_m = {}
west = "open"
east = "open"
south = "open"
north = "open"

[flow]
depth_m = 3.0
theta = 0.55

[hull]
shape = "semi_ellipsoid"
length_m = 6.0
breadth_m = 0.8
height_m = 0.6
subgrid_refinement = {}

[contact]
solver = "{}"

[motion]
z_m = 0.325
speed_m_s = 3.0
ramp_time_s = 0.5
heave_amplitude_m = 0.02
heave_period_s = 1.0

[time]
dt_s = {}
end_time_s = {}
)",
                     kXMin, kXMax, kYMin, kYMax, spacing, sc.refinement, sc.solver, kDt,
                     kDt * total_steps);
}

struct Result {
  SolverConfig config;
  long target = 0;
  int triangles = 0;
  double spacing = 0.0;
  int hull_cells_max = 0;
  int timed_steps = 0;  // completed timed steps
  double mean_iter = 0, mean_solves = 0, mean_tri = 0, mean_fact = 0, mean_inner = 0;
  int max_iter = 0, max_solves = 0, max_tri = 0, max_fact = 0;
  // Largest |eta| over the cells away from the hull (no Psi samples) after
  // the last completed step: centimetres for this case; metres flag a blow-up.
  double max_free_eta_m = 0;
  double mean_set_changes = 0;  // cells whose contact status (lambda > 0) flipped
  double mean_sample_ms = 0;
  double mean_step_ms = 0, max_step_ms = 0;
  double us_per_tri_step = 0;
  std::string failure;  // empty: all steps done
};

int CountContact(const HullSamples& hull, const FlowState& s, std::vector<char>* status) {
  status->assign(s.lambda_m2_s2.size(), 0);
  int n = 0;
  for (int i : hull.cells)
    if (s.lambda_m2_s2[i] > 0) {
      (*status)[i] = 1;
      ++n;
    }
  return n;
}

Result Run(const SolverConfig& sc, long target, int timed_steps) {
  Result r;
  r.config = sc;
  r.target = target;
  r.spacing = ChooseSpacing(target);
  const int total = kWarmupSteps + timed_steps;
  const CaseConfig cfg = ParseCaseConfig(CaseToml(r.spacing, sc, total), "benchmark.toml");
  FlowCase fc(cfg);
  r.triangles = fc.mesh().num_cells();
  if (std::abs(r.triangles - target) > 0.1 * target)
    throw std::runtime_error(fmt::format("mesh has {} triangles, not within 10% of {}",
                                         r.triangles, target));

  HullSamples hull;
  FlowState state = fc.InitialState(&hull);
  StepDiagnostics diag;
  std::vector<char> status_old, status_new;
  CountContact(hull, state, &status_old);
  double sum_iter = 0, sum_solves = 0, sum_tri = 0, sum_fact = 0, sum_inner = 0, sum_changes = 0;
  double sum_sample = 0, sum_step = 0;
  for (int n = 0; n < total; ++n) {
    const double t0 = n * kDt, t1 = (n + 1) * kDt;
    const auto s0 = Clock::now();
    fc.SampleHullAt(t1, &hull);
    const auto s1 = Clock::now();
    const FrameMotion frame{fc.FrameVelocity(t0), fc.FrameVelocity(t1)};
    const auto a0 = Clock::now();
    const bool ok = fc.step().Advance(kDt, &hull, frame, &state, &diag);
    const auto a1 = Clock::now();
    if (!ok) {
      r.failure = fmt::format("step {} ({}, t = {:.4g} s): {}", n + 1,
                              n < kWarmupSteps ? "warm-up" : "timed", t1, diag.message);
      break;
    }
    state.time_s = t1;
    CountContact(hull, state, &status_new);
    int changes = 0;
    for (size_t i = 0; i < status_new.size(); ++i) changes += status_new[i] != status_old[i];
    std::swap(status_old, status_new);
    if (n < kWarmupSteps) continue;

    const double sample_ms = std::chrono::duration<double, std::milli>(s1 - s0).count();
    const double step_ms = std::chrono::duration<double, std::milli>(a1 - a0).count();
    const ContactStepSummary& c = diag.contact;
    ++r.timed_steps;
    sum_iter += c.iterations;
    sum_solves += c.linear_solves;
    sum_tri += c.triangular_solves;
    sum_fact += c.factorizations;
    sum_inner += c.inner_iterations;
    sum_changes += changes;
    sum_sample += sample_ms;
    sum_step += step_ms;
    r.max_iter = std::max(r.max_iter, c.iterations);
    r.max_solves = std::max(r.max_solves, c.linear_solves);
    r.max_tri = std::max(r.max_tri, c.triangular_solves);
    r.max_fact = std::max(r.max_fact, c.factorizations);
    r.max_step_ms = std::max(r.max_step_ms, step_ms);
    r.hull_cells_max = std::max(r.hull_cells_max, static_cast<int>(hull.cells.size()));
  }
  for (int i = 0; i < r.triangles; ++i)
    if (hull.slot_of_cell[i] < 0)
      r.max_free_eta_m = std::max(r.max_free_eta_m, std::abs(state.eta_m[i]));
  if (r.timed_steps > 0) {
    const double k = r.timed_steps;
    r.mean_iter = sum_iter / k;
    r.mean_solves = sum_solves / k;
    r.mean_tri = sum_tri / k;
    r.mean_fact = sum_fact / k;
    r.mean_inner = sum_inner / k;
    r.mean_set_changes = sum_changes / k;
    r.mean_sample_ms = sum_sample / k;
    r.mean_step_ms = sum_step / k;
    r.us_per_tri_step = 1e3 * r.mean_step_ms / r.triangles;
  }
  return r;
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto p = line.find(':');
      if (p != std::string::npos) return line.substr(p + 2);
    }
  return "unknown";
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) {
      quick = true;
    } else {
      fmt::print(stderr, "usage: {} [--quick]\n", argv[0]);
      return 2;
    }
  }
  const std::vector<long> targets = quick ? std::vector<long>{5000}
                                          : std::vector<long>{5000, 20000, 80000};
  const int timed_steps = quick ? 10 : 50;
  const std::vector<SolverConfig> configs = {{"active_set", 4}, {"active_set", 1}, {"uzawa", 1}};

  fmt::print("elevation_step_benchmark{}\n", quick ? " --quick" : "");
  fmt::print("machine: {}, std::thread::hardware_concurrency = {}; one thread (the solver is "
             "single-threaded)\n",
             CpuModel(), std::thread::hardware_concurrency());
#ifdef NDEBUG
  const char* build = "NDEBUG";
#else
  const char* build = "assertions on";
#endif
  fmt::print("compiler: {} ({})\n", __VERSION__, build);
  fmt::print("case: semi-ellipsoid L 6 B 0.8 H 0.6 m, z_m 0.325 m, depth 3 m, boat_fixed, "
             "U 3 m/s (ramp 0.5 s), heave 0.02 m / 1 s\n"
             "      domain [{}, {}] x [{}, {}] m, open on all sides, dt {} s, theta 0.55, 1 layer, "
             "surface_iterations 1, no sponge\n",
             kXMin, kXMax, kYMin, kYMax, kDt);
  fmt::print("per row: {} warm-up steps (not timed), then {} timed steps; step = "
             "HydrostaticStep::Advance only (hull sampling in 'smp ms')\n",
             kWarmupSteps, timed_steps);
  fmt::print(
      "columns: it / ls / tri / fac = contact iterations (Newton or Uzawa) / linear solves / "
      "triangular solves / factorizations per step (mean, max);\n"
      "         pcg = mean PCG iterations per step; hull = hull cells sampled (max); dset = mean "
      "cells whose contact status (lambda > 0) flipped per step;\n"
      "         |eta| = max |eta| m off the hull cells after the last step (cm expected; metres = "
      "blow-up); x5k = us/tri-step over the 5k row\n\n");

  const std::string header = fmt::format(
      "{:<10} {:>1} {:>6} {:>6} {:>4} | {:>6} {:>3} | {:>6} {:>3} | {:>6} {:>4} | {:>4} {:>2} | "
      "{:>6} | {:>5} | {:>5} | {:>6} | {:>8} {:>8} | {:>11} | {:>5}",
      "solver", "r", "target", "tris", "hull", "it", "max", "ls", "max", "tri", "max", "fac",
      "mx", "pcg", "dset", "|eta|", "smp ms", "ms/step", "max ms", "us/tri-step", "x5k");
  fmt::print("{}\n{}\n", header, std::string(header.size(), '-'));

  std::vector<std::string> notes;
  std::vector<std::string> ratios;
  for (const SolverConfig& sc : configs) {
    double base = 0.0, at80k = 0.0;
    std::string incomplete;  // rows that did not finish their timed steps
    for (long target : targets) {
      Result r;
      try {
        r = Run(sc, target, timed_steps);
      } catch (const std::exception& e) {
        fmt::print("{:<10} {:>1} {:>6} ERROR: {}\n", sc.solver, sc.refinement, target, e.what());
        notes.push_back(fmt::format("{} r={} {}: {}", sc.solver, sc.refinement, target, e.what()));
        continue;
      }
      if (target == 5000 && r.timed_steps > 0) base = r.us_per_tri_step;
      if (target == 80000 && r.timed_steps > 0) at80k = r.us_per_tri_step;
      if ((target == 5000 || target == 80000) && !r.failure.empty())
        incomplete += fmt::format("{}{}k row: {} of {} timed steps", incomplete.empty() ? "" : ", ",
                                  target / 1000, r.timed_steps, timed_steps);
      const std::string x5k =
          base > 0 && r.timed_steps > 0 ? fmt::format("{:.2f}", r.us_per_tri_step / base) : "-";
      if (r.timed_steps > 0) {
        fmt::print(
            "{:<10} {:>1} {:>6} {:>6} {:>4} | {:>6.2f} {:>3} | {:>6.2f} {:>3} | {:>6.1f} {:>4} | "
            "{:>4.2f} {:>2} | {:>6.1f} | {:>5.1f} | {:>5.3f} | {:>6.3f} | {:>8.2f} {:>8.2f} | "
            "{:>11.3f} | {:>5}{}\n",
            sc.solver, sc.refinement, target, r.triangles, r.hull_cells_max, r.mean_iter,
            r.max_iter, r.mean_solves, r.max_solves, r.mean_tri, r.max_tri, r.mean_fact,
            r.max_fact, r.mean_inner, r.mean_set_changes, r.max_free_eta_m, r.mean_sample_ms,
            r.mean_step_ms, r.max_step_ms, r.us_per_tri_step, x5k,
            r.failure.empty() ? "" : fmt::format("  FAILED: {} of {} timed steps", r.timed_steps,
                                                 timed_steps));
      } else {
        fmt::print("{:<10} {:>1} {:>6} {:>6} {:>4} | FAILED before any timed step\n", sc.solver,
                   sc.refinement, target, r.triangles, "-");
      }
      if (!r.failure.empty())
        notes.push_back(fmt::format("{} r={} {} tris (spacing {} m): Advance failed at {}",
                                    sc.solver, sc.refinement, r.triangles, r.spacing, r.failure));
      else
        notes.push_back(fmt::format("{} r={} {} tris: spacing_m = {}", sc.solver, sc.refinement,
                                    r.triangles, r.spacing));
      std::fflush(stdout);
    }
    if (base > 0 && at80k > 0)
      ratios.push_back(fmt::format("  {:<10} r={}: (us/tri-step at 80k) / (at 5k) = {:.2f}{}",
                                   sc.solver, sc.refinement, at80k / base,
                                   incomplete.empty() ? "" : "  (" + incomplete + ")"));
    else
      ratios.push_back(fmt::format("  {:<10} r={}: (us/tri-step at 80k) / (at 5k) = n/a{}",
                                   sc.solver, sc.refinement, quick ? " (--quick)" : ""));
  }
  fmt::print("\nscaling:\n");
  for (const auto& s : ratios) fmt::print("{}\n", s);
  fmt::print("\nnotes:\n");
  for (const auto& s : notes) fmt::print("  {}\n", s);
  return 0;
}
