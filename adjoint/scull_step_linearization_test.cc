// Tangent and adjoint of one coupled scull step (adjoint/scull_step_linearization.h)
// on the CI-size quad (2.4k triangles, boat-fixed frame, surge, heave and
// pitch free, hull pressing on the water): against central differences of
// whole ScullModel::Step calls from a perturbed state, one state group at a
// time, and the dot-product test.
#include "adjoint/scull_step_linearization.h"

#include "adjoint/crew_linearization.h"
#include "solver/model/parameter_registry.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "adjoint/scull_state_vector_testing.h"
#include "tests/test_support.h"

namespace rowflow::adjoint {
namespace {

ScullStateVector Combine(double a, const ScullStateVector& x, double b, const ScullStateVector& y) {
  ScullStateVector r;
  r.q_old = a * x.q_old + b * y.q_old;
  r.q = a * x.q + b * y.q;
  r.flow_wrench = a * x.flow_wrench + b * y.flow_wrench;
  r.flow_wrench_old = a * x.flow_wrench_old + b * y.flow_wrench_old;
  r.wetted_area_m2 = a * x.wetted_area_m2 + b * y.wetted_area_m2;
  r.frame_velocity_m_s = a * x.frame_velocity_m_s + b * y.frame_velocity_m_s;
  r.u_m_s = a * x.u_m_s + b * y.u_m_s;
  r.head_m = a * x.head_m + b * y.head_m;
  r.eta_m = a * x.eta_m + b * y.eta_m;
  r.w_m_s = a * x.w_m_s + b * y.w_m_s;
  return r;
}

// Central differences of `step` (the state after a step at parameter
// offset e) at eps and eps/2 and their extrapolation, each against the
// tangent t: relative errors (eps, eps/2, extrapolated).
struct DifferenceErrors {
  double e1 = 0, e2 = 0, extrapolated = 0;
};
DifferenceErrors AgainstDifferences(const std::function<ScullStateVector(double)>& step,
                                    const ScullStateVector& t, double eps) {
  auto difference = [&](double e) { return Combine(0.5 / e, step(e), -0.5 / e, step(-e)); };
  const ScullStateVector d1 = difference(eps), d2 = difference(eps / 2);
  const ScullStateVector ex = Combine(4.0 / 3, d2, -1.0 / 3, d1);
  auto error = [&](const ScullStateVector& fd) {
    const ScullStateVector r = Combine(1.0, fd, -1.0, t);
    return std::sqrt(r.Dot(r) / t.Dot(t));
  };
  return {error(d1), error(d2), error(ex)};
}

// flow.pressure: the step with and without the correction.
class ScullStepLinearizationTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ScullStepLinearizationTest, TangentMatchesDifferencesAndAdjointIsItsTranspose) {
  CaseConfig config = testing::CaseFromToml(testing::QuadCrewTables("flow", 5.8) +
                                            testing::QuadCiMeshTables() + R"(
[run]
steps_per_stroke = 60
fixed_strokes = 1
average_strokes = 1
)");
  // The coupled Newton converged past the default 1e-7, whose last step
  // leaves about 1e-9 (relative) between the step's derivatives and those of
  // the converged equations differentiated here.
  config.scull->coupling_tolerance = 1e-11;
  // Strong bottom friction (2 m deep, C = 15), for its derivative to stand
  // out of the differences' round-off.
  config.flow.depth_m = 2.0;
  config.flow.chezy_m05_s = 15.0;
  // Direct-solve accuracy for the differences: friction changes a step by
  // parts in 1e6, below the default CG tolerance's noise over eps.
  config.contact.pcg_relative_tolerance = 1e-15;
  config.flow.pressure = GetParam();
  config.flow.nonhydrostatic_tolerance = 1e-14;
  fmt::print("flow.pressure = {}, {} layers\n", config.flow.pressure, config.flow.num_layers);
  ScullModel model(config);
  ScullState state = model.InitialState();
  ScullStepRecord rec;
  std::string message;
  // 25 steps into the drive: waves, heave and pitch under way.
  for (int n = 0; n < 25; ++n) ASSERT_TRUE(model.Step(&state, &rec, &message)) << message;
  const ScullState before = state;
  ScullState after = before;
  ScullStepTrace trace;
  model.CaptureSolverState(&after);
  ASSERT_TRUE(model.Step(&after, &rec, &message, &trace)) << message;
  const CrewLinearization crew(model);
  ScullStepLinearization lin(model, &crew);
  const FlowLinearizationSummary ls = lin.Linearize(before, after, trace);
  ASSERT_TRUE(ls.ok) << ls.message;
  int pressed = 0;
  for (double l : after.flow.lambda_m2_s2) pressed += l > 0;
  fmt::print("pressed cells {}, degenerate samples {}, q* = ({:.4f}, {:.5f}, {:.5f})\n", pressed,
             ls.degenerate_samples, after.q[0], after.q[1], after.q[2]);
  ASSERT_GT(pressed, 20);

  std::mt19937 rng(3);
  const ScullStateVector d = RandomStateDirection(lin.Zero(), &rng);

  auto step = [&](const ScullStateVector& dir, double e) {
    ScullState s = MovedAlong(before, dir, e);
    ScullStepRecord r;
    std::string msg;
    model.RestoreSolverState(after);  // the same kept factor for every run
    EXPECT_TRUE(model.Step(&s, &r, &msg)) << msg;
    return StateVectorOf(s);
  };
  const double eps = 1e-3;
  for (const std::string group : {"q_old", "q", "flow_wrench", "flow_wrench_old", "wetted_area",
                                  "frame_velocity", "u", "head", "eta", "w"}) {
    ScullStateVector dir = lin.Zero();
    if (group == "q_old") dir.q_old = d.q_old;
    if (group == "q") dir.q = d.q;
    if (group == "flow_wrench") dir.flow_wrench = d.flow_wrench;
    if (group == "flow_wrench_old") dir.flow_wrench_old = d.flow_wrench_old;
    if (group == "wetted_area") dir.wetted_area_m2 = d.wetted_area_m2;
    if (group == "frame_velocity") dir.frame_velocity_m_s = d.frame_velocity_m_s;
    if (group == "u") dir.u_m_s = d.u_m_s;
    if (group == "head") dir.head_m = d.head_m;
    if (group == "eta") dir.eta_m = d.eta_m;
    if (group == "w") {
      if (d.w_m_s.size() == 0) continue;
      dir.w_m_s = d.w_m_s;
    }
    ScullStateVector t;
    lin.Tangent(dir, {}, &t);
    auto difference = [&](double e) { return Combine(0.5 / e, step(dir, e), -0.5 / e, step(dir, -e)); };
    const ScullStateVector d1 = difference(eps), d2 = difference(eps / 2);
    const ScullStateVector ex = Combine(4.0 / 3, d2, -1.0 / 3, d1);
    auto error = [&](const ScullStateVector& fd) {
      const ScullStateVector r = Combine(1.0, fd, -1.0, t);
      return std::sqrt(r.Dot(r) / t.Dot(t));
    };
    auto part = [&](const ScullStateVector& fd) {
      return fmt::format("q {:.1e}, wrench {:.1e}, area {:.1e}, V {:.1e}, H {:.1e}",
                         (fd.q - t.q).norm() / std::max(t.q.norm(), 1e-300),
                         (fd.flow_wrench - t.flow_wrench).norm() / std::max(t.flow_wrench.norm(), 1e-300),
                         std::abs(fd.wetted_area_m2 - t.wetted_area_m2) /
                             std::max(std::abs(t.wetted_area_m2), 1e-300),
                         std::abs(fd.frame_velocity_m_s - t.frame_velocity_m_s) /
                             std::max(std::abs(t.frame_velocity_m_s), 1e-300),
                         (fd.head_m - t.head_m).norm() / std::max(t.head_m.norm(), 1e-300));
    };
    const double e1 = error(d1), e2 = error(d2), er = error(ex);
    fmt::print("d{:<16}: |FD - tangent| / |tangent| = {:.2e} (eps), {:.2e} (eps/2), ratio {:.2f}, "
               "extrapolated {:.2e} [{}]\n",
               group, e1, e2, e1 / e2, er, part(ex));
    EXPECT_LT(er, 1e-6) << group;
    // Below about 1e-7 the differences' round-off (the solvers' 1e-13
    // tolerances over eps) takes over from their truncation error.
    if (e2 > 1e-7) {
      EXPECT_GT(e1 / e2, 3.0) << group;
    }
  }
  // The step's constants: a model built at the moved values, from the same
  // state and the same kept factor.
  ScullParameterVector dp;
  dp.chezy_m05_s = 30.0;
  dp.ittc_a = 0.003;
  dp.ittc_b = 0.05;
  dp.form_factor_k = 0.02;
  dp.oar_force_scale = 1.0;
  // The step from `before` of a model built from c (the same kept factor).
  auto step_of = [&](const CaseConfig& c) {
    ScullModel moved(c);
    moved.RestoreSolverState(after);
    ScullState s = before;
    ScullStepRecord r;
    std::string msg;
    EXPECT_TRUE(moved.Step(&s, &r, &msg)) << msg;
    return StateVectorOf(s);
  };
  auto step_at = [&](const ScullParameterVector& dir, double e) {
    CaseConfig c = config;
    c.flow.chezy_m05_s += e * dir.chezy_m05_s;
    c.scull->drag.ittc_a += e * dir.ittc_a;
    c.scull->drag.ittc_b += e * dir.ittc_b;
    c.scull->drag.form_factor_k += e * dir.form_factor_k;
    c.scull->crew.oars.target_power_W *= 1 + e * dir.oar_force_scale;
    return step_of(c);
  };
  for (const std::string group : {"chezy", "ittc_a", "ittc_b", "form_factor_k", "oar_force_scale"}) {
    ScullParameterVector dir;
    if (group == "chezy") dir.chezy_m05_s = dp.chezy_m05_s;
    if (group == "ittc_a") dir.ittc_a = dp.ittc_a;
    if (group == "ittc_b") dir.ittc_b = dp.ittc_b;
    if (group == "form_factor_k") dir.form_factor_k = dp.form_factor_k;
    if (group == "oar_force_scale") dir.oar_force_scale = dp.oar_force_scale;
    ScullStateVector t;
    lin.Tangent(lin.Zero(), dir, &t);
    const DifferenceErrors de =
        AgainstDifferences([&](double e) { return step_at(dir, e); }, t, eps);
    const double e1 = de.e1, e2 = de.e2, er = de.extrapolated;
    fmt::print("d{:<16}: |FD - tangent| / |tangent| = {:.2e} (eps), {:.2e} (eps/2), ratio {:.2f}, "
               "extrapolated {:.2e}\n",
               group, e1, e2, e1 / e2, er);
    EXPECT_LT(er, 1e-6) << group;
    if (e2 > 1e-7) {
      EXPECT_GT(e1 / e2, 3.0) << group;
    }
  }

  // The crew parameters: a model built at the moved registry value.
  const std::vector<std::string>& names = crew.names();
  const ParameterRegistry registry(config);
  const std::map<std::string, double> crew_steps = {
      {"crew.rower_2.mass_kg", 1.0},         {"crew.rower_1.seat_x_m", 0.01},
      {"crew.rower_3.phase_offset", 0.002},  {"stroke.drive_fraction", 0.002},
      {"stroke.seat_travel_m", 0.005},       {"stroke.drive_trunk_start", 0.5},
      {"boat.center_of_mass_x_m", 0.01},     {"crew.rower_4.mass_kg", 1.0}};
  dp.crew = Eigen::VectorXd::Zero(names.size());
  for (const auto& [name, scale] : crew_steps) {
    const int i = static_cast<int>(std::find(names.begin(), names.end(), name) - names.begin());
    ASSERT_LT(i, static_cast<int>(names.size())) << name;
    dp.crew[i] = scale;
    ScullParameterVector dir;
    dir.crew = Eigen::VectorXd::Zero(names.size());
    dir.crew[i] = scale;
    ScullStateVector t;
    lin.Tangent(lin.Zero(), dir, &t);
    const double value = registry[registry.IndexOf(name)].get(config);
    auto step_crew = [&](double e) {
      return step_of(registry.Apply(config, {{name, value + e * scale}}));
    };
    const DifferenceErrors de = AgainstDifferences(step_crew, t, eps);
    fmt::print("d{:<26}: |FD - tangent| / |tangent| = {:.2e} (eps), {:.2e} (eps/2), ratio {:.2f}, "
               "extrapolated {:.2e}\n",
               name, de.e1, de.e2, de.e1 / de.e2, de.extrapolated);
    const double er = de.extrapolated;
    EXPECT_LT(er, 1e-6) << name;
  }

  ScullStateVector tangent, adj;
  lin.Tangent(d, dp, &tangent);
  const ScullStateVector w = RandomAdjointSeed(lin.Zero(), &rng);
  ScullParameterVector pbar;
  lin.Adjoint(w, &adj, &pbar);
  const double lhs = tangent.Dot(w),
               rhs = d.Dot(adj) + dp.chezy_m05_s * pbar.chezy_m05_s + dp.ittc_a * pbar.ittc_a +
                     dp.ittc_b * pbar.ittc_b + dp.form_factor_k * pbar.form_factor_k +
                     dp.oar_force_scale * pbar.oar_force_scale + dp.crew.dot(pbar.crew);
  fmt::print("dot-product test <J d, w> = {:.15e}, <d, J^T w> = {:.15e}, rel {:.2e}\n", lhs, rhs,
             std::abs(lhs - rhs) / std::abs(lhs));
  EXPECT_LT(std::abs(lhs - rhs), 1e-10 * std::abs(lhs));
}

INSTANTIATE_TEST_SUITE_P(Pressure, ScullStepLinearizationTest,
                         ::testing::Values("hydrostatic", "nonhydrostatic"));

}  // namespace
}  // namespace rowflow::adjoint
