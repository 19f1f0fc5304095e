// The sweeps of a fixed-length coupled run (adjoint/scull_sweep.h) on the CI
// quad (2.4k triangles, boat-fixed frame, all three degrees of freedom free,
// Chezy friction): the dot-product test between the tangent and adjoint
// sweeps, the adjoint gradient against central differences of whole runs,
// and the Taylor test, for an objective mixing the speed, drag and pitch
// groups.
#include "adjoint/scull_sweep.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <random>

#include "solver/model/scull_run.h"
#include "tests/test_support.h"

namespace rowflow::adjoint {
namespace {

CaseConfig SweepCase() {
  CaseConfig c = testing::CaseFromToml(testing::QuadCrewTables("flow", 5.8) +
                                       testing::QuadCiMeshTables() + R"(
[run]
steps_per_stroke = 30
fixed_strokes = 1
average_strokes = 1
)");
  c.scull->coupling_tolerance = 1e-11;
  c.contact.pcg_relative_tolerance = 1e-15;
  c.flow.depth_m = 2.0;
  c.flow.chezy_m05_s = 15.0;
  return c;
}

// The objective at the constants moved by e * dp, from `start`.
double ObjectiveAt(const CaseConfig& base, const ScullState& start, const Objective& objective,
                   const ScullParameterVector& dp, double e) {
  CaseConfig c = base;
  c.flow.chezy_m05_s += e * dp.chezy_m05_s;
  c.scull->drag.ittc_a += e * dp.ittc_a;
  c.scull->drag.ittc_b += e * dp.ittc_b;
  c.scull->drag.form_factor_k += e * dp.form_factor_k;
  c.scull->crew.oars.target_power_W *= 1 + e * dp.oar_force_scale;
  ScullModel model(c);
  const ScullRunSummary sum = RunScull(model, nullptr, nullptr, &start);
  EXPECT_TRUE(sum.ok()) << sum.message;
  return objective.Evaluate(sum.outputs);
}

// The adjoint's derivative along one constant against central differences
// of whole runs at steps eps, eps/2, eps/4 of the constant's value (Chezy,
// a, b, k; the relative oar force scale), Richardson-extrapolated twice; the
// two extrapolations' spread is the differences' own resolution (round-off
// of whole-run differences), relative to the derivative.
struct DifferenceCheck {
  double adjoint = 0, extrapolated = 0, rel = 0, resolution = 0;
};
DifferenceCheck CheckByDifferences(const CaseConfig& config, const ScullState& start,
                                   const Objective& objective, const ScullParameterVector& g,
                                   const std::string& name, double eps) {
  ScullParameterVector dir;
  double scale = 0;
  DifferenceCheck c;
  if (name == "chezy") { dir.chezy_m05_s = scale = config.flow.chezy_m05_s; c.adjoint = g.chezy_m05_s; }
  if (name == "ittc_a") { dir.ittc_a = scale = config.scull->drag.ittc_a; c.adjoint = g.ittc_a; }
  if (name == "ittc_b") { dir.ittc_b = scale = config.scull->drag.ittc_b; c.adjoint = g.ittc_b; }
  if (name == "form_factor_k") {
    dir.form_factor_k = scale = config.scull->drag.form_factor_k;
    c.adjoint = g.form_factor_k;
  }
  if (name == "oar_force_scale") { dir.oar_force_scale = scale = 1.0; c.adjoint = g.oar_force_scale; }
  auto fd = [&](double e) {
    return (ObjectiveAt(config, start, objective, dir, e) -
            ObjectiveAt(config, start, objective, dir, -e)) / (2 * e * scale);
  };
  const double d1 = fd(eps), d2 = fd(eps / 2), d3 = fd(eps / 4);
  const double ex1 = (4 * d2 - d1) / 3;
  c.extrapolated = (4 * d3 - d2) / 3;
  c.rel = std::abs(c.extrapolated - c.adjoint) / std::abs(c.adjoint);
  c.resolution = std::abs(c.extrapolated - ex1) / std::abs(c.adjoint);
  fmt::print("dJ/d{:<16} adjoint {:.10e}, differences {:.10e} {:.10e} {:.10e}, extrapolated "
             "{:.10e}: rel {:.2e} (differences' resolution {:.1e})\n",
             name, c.adjoint, d1, d2, d3, c.extrapolated, c.rel, c.resolution);
  return c;
}

// The state after `strokes` strokes of `config` from its initial state.
ScullState WarmStart(const CaseConfig& config, int strokes) {
  CaseConfig c = config;
  c.scull->fixed_strokes = strokes;
  c.scull->average_strokes = 1;
  DeriveRowingTime(&c);
  ScullModel warm(c);
  ScullState start;
  EXPECT_TRUE(RunScull(warm, nullptr, &start).ok());
  return start;
}

// The mixed objective of both tests: speed, drag, pitch and heave groups.
Objective MixedObjective() {
  return Objective::Parse("mean_speed_m_s + 0.002*mean_drag_N + 0.5*pitch_rms_deg + 20*heave_rms_m");
}

double Dot(const ScullParameterVector& a, const ScullParameterVector& b) {
  return a.chezy_m05_s * b.chezy_m05_s + a.ittc_a * b.ittc_a + a.ittc_b * b.ittc_b +
         a.form_factor_k * b.form_factor_k + a.oar_force_scale * b.oar_force_scale;
}

TEST(ScullSweep, AdjointMatchesTangentDifferencesAndTaylor) {
  const CaseConfig config = SweepCase();
  // The start: two strokes from the case's initial state.
  const ScullState start = WarmStart(config, 2);
  const Objective objective = MixedObjective();
  ScullModel model(config);

  CheckpointOptions budget;
  budget.budget_states = 6;  // 30 steps: recomputation between checkpoints
  const SweepResult adj = AdjointSweep(model, start, objective, budget);
  ASSERT_TRUE(adj.ok) << adj.message;
  fmt::print("adjoint: J = {:.12g}, steps {}, states held {}, recompute factor {:.2f}, "
             "{:.2f} MB per state, degenerate samples {}\n",
             adj.objective, adj.steps, adj.checkpoints.max_states_held,
             adj.checkpoints.recompute_factor, adj.state_megabytes, adj.degenerate_samples);
  const ScullParameterVector& g = adj.parameter_gradient;
  fmt::print("dJ/d(chezy, a, b, k, oar scale) = ({:.6e}, {:.6e}, {:.6e}, {:.6e}, {:.6e})\n",
             g.chezy_m05_s, g.ittc_a, g.ittc_b, g.form_factor_k, g.oar_force_scale);

  // 1. Dot product: the tangent sweep's dJ for a direction (constants and
  //    start state) against the adjoint's gradient dotted with it.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  ScullParameterVector dp;
  dp.chezy_m05_s = 3.0 * uni(rng);
  dp.ittc_a = 0.01 * uni(rng);
  dp.ittc_b = 0.1 * uni(rng);
  dp.form_factor_k = 0.05 * uni(rng);
  dp.oar_force_scale = 0.1 * uni(rng);
  ScullStepLinearization shape(model);
  ScullStateVector ds = shape.Zero();
  ds.q[1] = 1e-3 * uni(rng);
  ds.q[2] = 1e-4 * uni(rng);
  ds.q_old[0] = 1e-3 * uni(rng);
  for (Eigen::Index i = 0; i < ds.head_m.size(); ++i) ds.head_m[i] = 1e-4 * uni(rng);
  const SweepResult tan = TangentSweep(model, start, ds, dp, objective);
  ASSERT_TRUE(tan.ok) << tan.message;
  const double via_adjoint = Dot(g, dp) + adj.start_gradient.Dot(ds);
  fmt::print("dot product: tangent dJ = {:.15e}, adjoint <grad, d> = {:.15e}, rel {:.2e}\n",
             tan.d_objective, via_adjoint,
             std::abs(tan.d_objective - via_adjoint) / std::abs(tan.d_objective));
  EXPECT_NEAR(tan.objective, adj.objective, 1e-12 * std::abs(adj.objective));
  EXPECT_LT(std::abs(tan.d_objective - via_adjoint), 1e-10 * std::abs(tan.d_objective));

  // 2. Against central differences of whole runs, one constant at a time:
  //    steps of 0.25, 0.125 and 0.0625 % of each constant (2, 1, 0.5 % for
  //    the Chezy coefficient, whose effect on J here is a few parts in 1e9
  //    per percent), Richardson-extrapolated twice. The two extrapolations'
  //    spread is the differences' own resolution (round-off of whole-run
  //    differences): the adjoint must agree to 1e-6, or, where that
  //    resolution is coarser than 1e-6 (the cause shown), to twice it and
  //    never worse than 1e-5.
  for (const std::string name : {"chezy", "ittc_a", "ittc_b", "form_factor_k", "oar_force_scale"}) {
    const DifferenceCheck c =
        CheckByDifferences(config, start, objective, g, name, name == "chezy" ? 2e-2 : 2.5e-3);
    if (c.rel >= 1e-6) {
      EXPECT_LT(c.rel, 2 * c.resolution) << name << ": worse than the differences resolve";
      EXPECT_LT(c.rel, 1e-5) << name;
    }
  }

  // 3. Taylor: |J(p + h dp) - J(p) - h grad.dp| falls at rate 2 (or
  //    faster, where the second derivative along dp is small, as for the
  //    pitch) over four halvings from h = 0.8, for the mixed objective and
  //    for each group alone (speed, drag, pitch), each with its own adjoint
  //    gradient; a wrong gradient would leave rate 1.
  for (const std::string text :
       {objective.text(), std::string("mean_speed_m_s"), std::string("mean_drag_N"),
        std::string("pitch_rms_deg")}) {
    const Objective o = Objective::Parse(text);
    const SweepResult a = text == objective.text() ? adj : AdjointSweep(model, start, o, budget);
    ASSERT_TRUE(a.ok) << a.message;
    const double j0 = a.objective, slope = Dot(a.parameter_gradient, dp);
    double previous = 0;
    std::string rates, remainders;
    for (int k = 0; k < 5; ++k) {
      const double h = 0.8 / (1 << k);
      const double r = std::abs(ObjectiveAt(config, start, o, dp, h) - j0 - h * slope);
      remainders += fmt::format(" {:.2e}", r);
      if (k > 0) {
        const double rate = std::log2(previous / r);
        rates += fmt::format(" {:.2f}", rate);
        EXPECT_GT(rate, 1.8) << text << ", halving " << k;
      }
      previous = r;
    }
    fmt::print("Taylor, {}: remainders{} (h = 0.8 / 2^k), rates{}\n", text, remainders, rates);
  }
}

// The surge-only mode (linear hydrostatic restoring and damping, no flow):
// the same dot-product, difference and Taylor checks, over two strokes.
TEST(ScullSweep, SurgeOnlyAdjointMatchesTangentAndDifferences) {
  CaseConfig config = testing::CaseFromToml(testing::QuadCrewTables("surge_only", 5.8) + R"(
[run]
steps_per_stroke = 60
fixed_strokes = 2
average_strokes = 2
)");
  const ScullState start = WarmStart(config, 3);
  const Objective objective = MixedObjective();
  ScullModel model(config);
  CheckpointOptions budget;
  budget.budget_states = 10;  // 120 steps: recomputation between checkpoints
  const SweepResult adj = AdjointSweep(model, start, objective, budget);
  ASSERT_TRUE(adj.ok) << adj.message;
  const ScullParameterVector& g = adj.parameter_gradient;
  ScullParameterVector dp;
  dp.ittc_a = 0.004;
  dp.ittc_b = -0.05;
  dp.form_factor_k = 0.02;
  dp.oar_force_scale = 0.07;
  ScullStateVector ds;
  ds.q = {1e-3, -2e-4, 3e-5};
  ds.q_old = {-1e-3, 1e-4, -2e-5};
  const SweepResult tan = TangentSweep(model, start, ds, dp, objective);
  ASSERT_TRUE(tan.ok) << tan.message;
  const double via_adjoint = Dot(g, dp) + adj.start_gradient.Dot(ds);
  fmt::print("surge-only: recompute factor {:.2f}; dot product: tangent {:.15e}, adjoint "
             "{:.15e}, rel {:.2e}\n",
             adj.checkpoints.recompute_factor, tan.d_objective, via_adjoint,
             std::abs(tan.d_objective - via_adjoint) / std::abs(tan.d_objective));
  EXPECT_LT(std::abs(tan.d_objective - via_adjoint), 1e-10 * std::abs(tan.d_objective));
  for (const std::string name : {"ittc_a", "ittc_b", "form_factor_k", "oar_force_scale"})
    EXPECT_LT(CheckByDifferences(config, start, objective, g, name, 2.5e-3).rel, 1e-6) << name;
  double previous = 0;
  std::string rates;
  for (int k = 0; k < 5; ++k) {
    const double h = 0.8 / (1 << k);
    const double r = std::abs(ObjectiveAt(config, start, objective, dp, h) - adj.objective - h * Dot(g, dp));
    if (k > 0) {
      rates += fmt::format(" {:.2f}", std::log2(previous / r));
      EXPECT_GT(std::log2(previous / r), 1.8) << "halving " << k;
    }
    previous = r;
  }
  fmt::print("surge-only Taylor rates:{}\n", rates);
}

}  // namespace
}  // namespace rowflow::adjoint
