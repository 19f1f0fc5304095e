// Helpers for the system tests: build cases from TOML text, run the
// hydrostatic step directly on a state the test prepares.
#pragma once

#include <cmath>
#include <cstdio>
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <sys/wait.h>

#include <cstdlib>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "solver/model/case_config.h"
#include "solver/model/flow_case.h"
#include "solver/model/flow_run.h"
#include "solver/model/scull_run.h"

namespace rowflow::testing {

// `s` single-quoted for /bin/sh.
inline std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// A whole file's bytes ("" when it cannot be read).
inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Writes `text` to `path`, creating its directory.
inline void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

// Writes `text` to a file called `name` in the system's temporary
// directory and returns its path.
inline std::string WriteTempFile(const std::string& name, const std::string& text) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / name;
  WriteText(path, text);
  return path.string();
}

// What a command-line run gave: its exit code (-1: it did not exit
// normally) and its standard output and error.
struct CliRun {
  int exit_code = -1;
  std::string out, err;
};

// Runs `binary args...` through /bin/sh with no input, standard output and
// error captured in dir/<stem>.stdout and dir/<stem>.stderr (kept there for
// a failing test's inspection).
inline CliRun RunCli(const std::string& binary, const std::vector<std::string>& args,
                     const std::filesystem::path& dir, const std::string& stem) {
  const std::filesystem::path out = dir / (stem + ".stdout"), err = dir / (stem + ".stderr");
  std::string cmd = ShellQuote(binary);
  for (const std::string& a : args) cmd += " " + ShellQuote(a);
  cmd += " >" + ShellQuote(out.string()) + " 2>" + ShellQuote(err.string()) + " </dev/null";
  const int status = std::system(cmd.c_str());
  CliRun r;
  if (status != -1 && WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  r.out = ReadText(out);
  r.err = ReadText(err);
  return r;
}

// The command line that runs `binary` on `ranks` MPI processes (OpenMPI's
// mpirun, oversubscribed: CI has two cores). Under the sanitizers the ranks
// run without LeakSanitizer: OpenMPI dlcloses its components at
// MPI_Finalize, so their start-up allocations are reported from
// "<unknown module>" frames that no suppression can name. AddressSanitizer
// and UBSan stay on in the ranks, and the same code runs with leak checks
// in the single-process runs of the same tests.
// A random point in [lo, max(lo, hi)] at which a fault test kills a run:
// the draws of one test process come from one seed, ROWFLOW_FAULT_SEED if
// set (to repeat a failing draw), else a fresh one; printed either way.
inline int RandomKillPoint(int lo, int hi) {
  static std::mt19937_64 random = [] {
    const char* given = std::getenv("ROWFLOW_FAULT_SEED");
    const unsigned long long seed = given && *given ? std::strtoull(given, nullptr, 10) : std::random_device{}();
    fmt::print("  kill points drawn with ROWFLOW_FAULT_SEED={}\n", seed);
    std::fflush(stdout);  // not to be flushed again by a forked child
    return std::mt19937_64(seed);
  }();
  return std::uniform_int_distribution<int>(lo, std::max(lo, hi))(random);
}

inline std::vector<std::string> MpirunCommand(int ranks, const std::string& binary) {
  const char* asan = std::getenv("ASAN_OPTIONS");
  return {"env", std::string("ASAN_OPTIONS=") + (asan ? std::string(asan) + ":" : std::string()) + "detect_leaks=0",
          "mpirun", "--oversubscribe", "-np", std::to_string(ranks), binary};
}

// The final state of a scull case's own run (its [run] settings): a stored
// start for fixed-length runs. Throws std::runtime_error if the run fails.
inline ScullState StateAfterRun(const CaseConfig& config) {
  ScullModel model(config);
  ScullState state;
  const ScullRunSummary summary = RunScull(model, nullptr, &state);
  if (!summary.ok()) throw std::runtime_error("StateAfterRun: " + summary.message);
  return state;
}

inline CaseConfig CaseFromToml(const std::string& toml) {
  return ParseCaseConfig(toml, "test.toml");
}

// A closed rectangular channel [0, length] x [0, width] of still water,
// without hull: the basin of the seiche tests. flow_keys: further lines of
// its [flow] table ("num_layers = 2\n" ...).
inline std::unique_ptr<FlowCase> ClosedChannel(double length_m, double width_m, double spacing_m,
                                               double depth_m, double theta, double dt_s,
                                               const std::string& flow_keys = "") {
  return std::make_unique<FlowCase>(CaseFromToml(fmt::format(R"(
[mesh]
x_min_m = 0.0
x_max_m = {}
y_min_m = 0.0
y_max_m = {}
spacing_m = {}
[flow]
depth_m = {}
theta = {}
{}
[hull]
enabled = false
[time]
dt_s = {}
end_time_s = 1.0
)", length_m, width_m, spacing_m, depth_m, theta, flow_keys, dt_s)));
}

// Advances `state` num_steps times with the case's prescribed hull and
// frame; calls `each` after every step. Returns false on a step failure.
inline bool Advance(FlowCase& fc, FlowState* state, int num_steps,
                    const std::function<void(const FlowState&, const StepDiagnostics&)>& each = {}) {
  HullSamples hull;
  StepDiagnostics diag;
  const double dt = fc.config().time.dt_s;
  for (int n = 0; n < num_steps; ++n) {
    const double t0 = state->time_s, t1 = t0 + dt;
    fc.SampleHullAt(t1, &hull);
    FrameMotion frame{fc.FrameVelocity(t0), fc.FrameVelocity(t1)};
    Eigen::VectorXd guess;
    if (fc.has_hull()) fc.PredictHead(*state, hull, t0, t1, &guess);
    if (!fc.step().Advance(dt, fc.has_hull() ? &hull : nullptr, frame, state, &diag,
                           fc.has_hull() ? &guess : nullptr)) {
      std::fprintf(stderr, "step %d (t = %g s) failed: %s\n", n + 1, t1, diag.message.c_str());
      return false;
    }
    if (each) each(*state, diag);
  }
  return true;
}

// Sets eta = head = level + f(x, y) at cell centroids (no hull under it).
inline void SetElevation(const FlowCase& fc, FlowState* s,
                         const std::function<double(double, double)>& f) {
  for (int i = 0; i < fc.mesh().num_cells(); ++i) {
    const auto c = fc.mesh().cell_centroid(i);
    s->eta_m[i] += f(c.x(), c.y());
    s->head_m[i] = s->eta_m[i];
  }
}

// Sets a plane pulse travelling along `direction` (unit), centred at
// `centre`, with the velocity of a progressive long wave.
inline void SetPlanePulse(FlowCase& fc, FlowState* s, const Eigen::Vector2d& centre,
                   const Eigen::Vector2d& direction, double amplitude_m, double width_m) {
  const double h = fc.config().flow.depth_m, g = fc.config().flow.gravity_m_s2;
  auto eta = [&](const Eigen::Vector2d& p) {
    const double d = (p - centre).dot(direction);
    return amplitude_m * std::exp(-d * d / (2 * width_m * width_m));
  };
  SetElevation(fc, s, [&](double x, double y) { return eta({x, y}); });
  const Mesh& m = fc.mesh();
  for (int j = 0; j < m.num_edges(); ++j) {
    if (m.is_boundary_edge(j) && m.edge_boundary_kind(j) == BoundaryKind::kWall) continue;
    const double un = std::sqrt(g / h) * eta(m.edge_midpoint(j)) * direction.dot(m.edge_normal(j));
    for (int k = 0; k < s->u_m_s.rows(); ++k) s->u_m_s(k, j) = un;
  }
}

// The case tables of a coxless quad on the racing-shell preset (52 kg boat,
// 4 x 90 kg, 500 W each, boat-fixed frame) in `mode` ("flow" or
// "surge_only"), starting at `initial_speed_m_s`; mesh, flow and run tables
// are the caller's; `hull_extra` goes into [hull].
inline std::string QuadCrewTables(const std::string& mode, double initial_speed_m_s,
                                  const std::string& hull_extra = "") {
  return fmt::format(R"(
frame = "boat_fixed"
[hull]
shape = "racing_shell"
preset = "quad"
{}
[boat]
mode = "{}"
mass_kg = 52.0
pitch_inertia_kg_m2 = 700.0
[crew]
masses_kg = [90.0, 90.0, 90.0, 90.0]
seat_x_m = [2.6, 1.2, -0.2, -1.6]
[oars]
target_power_W = 500.0
[dynamics]
initial_speed_m_s = {}
)",
                     hull_extra, mode, initial_speed_m_s);
}

// [mesh] and [flow] of a CI-size open basin for the quad (2.4k triangles,
// 0.4 m along the hull, 5 m deep, sponge layers).
inline std::string QuadCiMeshTables() {
  return R"(
[mesh]
x_min_m = -12.0
x_max_m = 8.0
y_min_m = -3.0
y_max_m = 3.0
spacing_m = 0.6
refine_spacing_m = 0.4
refine_x_min_m = -7.0
refine_x_max_m = 7.0
refine_y_min_m = -0.5
refine_y_max_m = 0.5
grading_length_m = 1.0
west = "open"
east = "open"
south = "open"
north = "open"
[flow]
depth_m = 5.0
sponge_width_m = 1.5
)";
}

// The CI quad (2.4k triangles, 30 steps per stroke, flow mode, 5.8 m/s),
// its periodic start after at most 3 strokes: the case of the CLI tests'
// studies.
inline std::string CiQuadStudyCase() {
  return "name = \"ci_quad\"\n" + QuadCrewTables("flow", 5.8) + QuadCiMeshTables() + R"(
[run]
steps_per_stroke = 30
min_strokes = 2
max_strokes = 3
average_strokes = 1
)";
}

// One stroke (30 steps) of the CI quad in flow mode for derivative tests:
// the coupled Newton converged to 1e-11 and the constraint's CG to 1e-15 (so
// that differences resolve the derivatives), and, with `friction`, 2 m of
// water and Chezy 15 (bottom friction large enough to be seen).
inline CaseConfig CiQuadDerivativeCase(bool friction) {
  CaseConfig c = CaseFromToml(QuadCrewTables("flow", 5.8) + QuadCiMeshTables() +
                              "[run]\nsteps_per_stroke = 30\nfixed_strokes = 1\naverage_strokes = 1\n");
  c.scull->coupling_tolerance = 1e-11;
  c.contact.pcg_relative_tolerance = 1e-15;
  if (friction) {
    c.flow.depth_m = 2.0;
    c.flow.chezy_m05_s = 15.0;
  }
  return c;
}

// The surge-only quad with dynamic oars (500 W each at the handles), 60
// steps per stroke, `fixed_strokes` strokes averaged over the last
// `average_strokes`; with `staggered`, the rowers' phase offsets 0.004,
// 0.034, 0.012, -0.016, so that no catch falls on a step's end (where a
// difference would straddle the catch step's two one-sided derivatives).
inline CaseConfig DynamicQuadCase(int fixed_strokes, int average_strokes, bool staggered) {
  std::string toml = QuadCrewTables("surge_only", 5.8) +
                     fmt::format("[run]\nsteps_per_stroke = 60\nfixed_strokes = {}\n"
                                 "average_strokes = {}\n",
                                 fixed_strokes, average_strokes);
  toml.replace(toml.find("target_power_W = 500.0"), 22,
               "model = \"dynamic\"\ntarget_power_W = 500.0");
  CaseConfig c = CaseFromToml(toml);
  if (staggered) {
    const double offsets[4] = {0.004, 0.034, 0.012, -0.016};
    for (int i = 0; i < 4; ++i) c.scull->crew.rowers[i].phase_offset = offsets[i];
  }
  return c;
}

}  // namespace rowflow::testing
