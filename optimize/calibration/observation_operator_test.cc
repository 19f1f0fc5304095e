// The observation operator (optimize/calibration/observation_operator.h):
// its values against the synthesizer's at the same pixels, its surge
// derivative against differences, and the calibration Jacobian it gives
// from tangent sweeps against central differences of whole runs.
#include "optimize/calibration/observation_operator.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "adjoint/scull_sweep.h"
#include "optimize/calibration/calibration_test_support.h"
#include "optimize/calibration/synthetic_video.h"
#include "solver/model/scull_run.h"
#include "tests/test_support.h"

namespace rowflow::calibration {
namespace {

CaseConfig OneStroke() { return testing::CiQuadDerivativeCase(true); }

VideoOptions View() { return testing::CiQuadView(); }

// The run of `config` from its initial state fed to `op`.
void Observe(const CaseConfig& config, ObservationOperator* op) {
  ScullModel model(config);
  ASSERT_TRUE(ObserveScullRun(model, op).ok());
}

// Noise-free data of the case at its own parameters.
WaveFrames Truth(const CaseConfig& config) { return SynthesizeScullVideo(config, View()).frames; }

TEST(ObservationOperator, ReproducesTheSynthesizedFramesAndItsSurgeDerivative) {
  const CaseConfig config = OneStroke();
  const WaveFrames data = Truth(config);
  ASSERT_GT(data.nt(), 20u);
  ScullModel model(config);
  const FlowCase& fc = *model.flow_case();
  ObservationOperator op(fc.mesh(), fc.step().locator(), data, true, config.motion.x0_m);
  Observe(config, &op);
  ASSERT_EQ(op.values().size(), op.data_values().size());
  EXPECT_EQ(op.uncovered(), 0);
  EXPECT_LT((op.values() - op.data_values()).cwiseAbs().maxCoeff(), 1e-14);
  fmt::print("{} frames, {} observations; largest |eta| {:.4f} m\n", data.nt(), op.num_observations(),
             op.data_values().cwiseAbs().maxCoeff());

  // d y / d S at one level pair: the tangent with d eta = 0, d S = 1 against
  // central differences of the surge (the P1 field is linear in each cell:
  // exact while the pixels stay in their cells).
  ScullState s = model.InitialState();
  ScullStepRecord rec;
  std::string msg;
  for (int n = 0; n < 12; ++n) ASSERT_TRUE(model.Step(&s, &rec, &msg)) << msg;
  ScullState s1 = s;
  ASSERT_TRUE(model.Step(&s1, &rec, &msg)) << msg;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(s.flow.eta_m.size());
  auto values_at = [&](double ds, Eigen::VectorXd* tangent) {
    op.Begin();
    op.AddLevel(s.time_s, s.flow.eta_m, s.q[0] + ds, &zero, 1.0);
    op.AddLevel(s1.time_s, s1.flow.eta_m, s1.q[0] + ds, &zero, 1.0);
    if (tangent) *tangent = op.tangent();
    return op.values();
  };
  Eigen::VectorXd t;
  const Eigen::VectorXd v0 = values_at(0.0, &t);
  const double h = 1e-6;
  const Eigen::VectorXd fd = (values_at(h, nullptr) - values_at(-h, nullptr)) / (2 * h);
  double num = 0, den = 0;
  int n = 0;
  for (Eigen::Index k = 0; k < v0.size(); ++k) {
    if (std::isnan(v0[k])) continue;
    num += (fd[k] - t[k]) * (fd[k] - t[k]);
    den += t[k] * t[k];
    ++n;
  }
  ASSERT_GT(n, 100);
  fmt::print("d y / d surge: {} observations, |FD - tangent| / |tangent| = {:.2e}\n", n, std::sqrt(num / den));
  EXPECT_LT(std::sqrt(num / den), 1e-5);
}

// The derivative with respect to the data's time offset: rate() against
// central differences of whole runs observed with offsets +-h. Frame times
// at 15 Hz against levels every period / 30 (1/20 s): every third frame
// falls on a level, where the rate jumps (one-sided); those frames are
// left out, and so are the points that change cell between the runs (the
// P1 field's gradient jumps across edges); the others are linear in time
// to round-off.
TEST(ObservationOperator, TimeRateMatchesDifferencesOfTheTimeOffset) {
  const CaseConfig config = OneStroke();
  const WaveFrames data = Truth(config);
  ScullModel model(config);
  const FlowCase& fc = *model.flow_case();
  ObservationOperator op(fc.mesh(), fc.step().locator(), data, true, config.motion.x0_m);
  const double dt = config.scull->crew.stroke.period_s() / config.scull->steps_per_stroke;
  auto at = [&](double tau) {
    op.set_time_offset_s(tau);
    Observe(config, &op);
    return Eigen::VectorXd(op.values());
  };
  const Eigen::VectorXd v0 = at(0.0), rate = op.rate();
  const std::vector<int> cells = op.cells();
  std::vector<char> same(cells.size(), 1);
  const double h = 1e-6;
  const Eigen::VectorXd plus = at(h);
  for (size_t k = 0; k < cells.size(); ++k) same[k] &= op.cells()[k] == cells[k];
  const Eigen::VectorXd minus = at(-h);
  for (size_t k = 0; k < cells.size(); ++k) same[k] &= op.cells()[k] == cells[k];
  const Eigen::VectorXd fd = (plus - minus) / (2 * h);
  double num = 0, den = 0;
  int counted = 0;
  for (Eigen::Index k = 0; k < v0.size(); ++k) {
    const double t = data.time_s[op.frame_of(static_cast<int>(k))];
    const double phase = t / dt - std::round(t / dt);
    if (std::abs(phase) < 1e-3 || !same[k] || std::isnan(v0[k]) || std::isnan(fd[k])) continue;
    num += (fd[k] - rate[k]) * (fd[k] - rate[k]);
    den += rate[k] * rate[k];
    ++counted;
  }
  ASSERT_GT(counted, 5000);
  fmt::print("d y / d tau: {} observations, |y_t| = {:.3e} m/s, |FD - rate| / |rate| = {:.2e}\n", counted,
             std::sqrt(den), std::sqrt(num / den));
  EXPECT_LT(std::sqrt(num / den), 1e-6);
}

// The calibration's Jacobian columns: the tangent sweep of a step constant
// through the operator against central differences of whole runs, over the
// observations whose points stay in their cells in every run of the
// differences (elsewhere the P1 field's kink makes the derivative
// one-sided; their share is printed). Steps of 1e-4 and 5e-5 of each
// constant (2e-2, 1e-2 for the Chezy coefficient, whose effect is small);
// the extrapolation removes the differences' second-order error.
TEST(ObservationOperator, TangentSweepJacobianMatchesDifferencesOfWholeRuns) {
  const CaseConfig config = OneStroke();
  const WaveFrames data = Truth(config);
  ScullModel model(config);
  const FlowCase& fc = *model.flow_case();
  ObservationOperator op(fc.mesh(), fc.step().locator(), data, true, config.motion.x0_m);
  const ScullState start = model.InitialState();
  const adjoint::Objective objective = adjoint::Objective::Parse("mean_speed_m_s");
  adjoint::ScullStepLinearization shape(model);
  for (const std::string name : {"ittc_a", "form_factor_k", "oar_force_scale", "chezy"}) {
    adjoint::ScullParameterVector dp;
    double scale = 0;
    if (name == "ittc_a") dp.ittc_a = scale = config.scull->drag.ittc_a;
    if (name == "form_factor_k") dp.form_factor_k = scale = config.scull->drag.form_factor_k;
    if (name == "oar_force_scale") dp.oar_force_scale = scale = 1.0;
    if (name == "chezy") dp.chezy_m05_s = scale = config.flow.chezy_m05_s;
    // Tangent.
    op.Begin();
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(start.flow.eta_m.size());
    op.AddLevel(start.time_s, start.flow.eta_m, start.q[0], &zero, 0.0);
    const adjoint::SweepResult tan = adjoint::TangentSweep(
        model, start, shape.Zero(), dp, objective,
        [&](int, const ScullState& after, const adjoint::ScullStateVector& d) {
          op.AddLevel(after.time_s, after.flow.eta_m, after.q[0], &d.eta_m, d.q[0]);
        });
    ASSERT_TRUE(tan.ok) << tan.message;
    op.Finish();
    const Eigen::VectorXd jac = op.tangent() / scale;  // per unit of the constant
    const std::vector<int> cells = op.cells();
    // Differences; an observation counts where every run kept its cell.
    std::vector<char> same(cells.size(), 1);
    auto run_at = [&](double e) {
      CaseConfig c = config;
      c.scull->drag.ittc_a += e * dp.ittc_a;
      c.scull->drag.form_factor_k += e * dp.form_factor_k;
      c.scull->crew.oars.target_power_W *= 1 + e * dp.oar_force_scale;
      c.flow.chezy_m05_s += e * dp.chezy_m05_s;
      Observe(c, &op);
      for (size_t k = 0; k < cells.size(); ++k) same[k] &= op.cells()[k] == cells[k];
      return Eigen::VectorXd(op.values());
    };
    const double eps = name == "chezy" ? 2e-2 : 1e-4;
    const Eigen::VectorXd d1 = (run_at(eps) - run_at(-eps)) / (2 * eps * scale);
    const Eigen::VectorXd d2 = (run_at(eps / 2) - run_at(-eps / 2)) / (eps * scale);
    const Eigen::VectorXd ex = (4 * d2 - d1) / 3;
    double num = 0, den = 0, spread = 0;
    int counted = 0, moved = 0;
    for (Eigen::Index k = 0; k < jac.size(); ++k) {
      if (std::isnan(ex[k]) || std::isnan(jac[k])) continue;
      if (!same[k]) {
        ++moved;
        continue;
      }
      ++counted;
      num += (ex[k] - jac[k]) * (ex[k] - jac[k]);
      den += jac[k] * jac[k];
      spread += (d2[k] - d1[k]) * (d2[k] - d1[k]);
    }
    const double rel = std::sqrt(num / den);
    fmt::print("d y / d {:<16}: |J| = {:.3e} m per unit over {} observations ({} moved cell), |FD - tangent| / "
               "|tangent| = {:.2e} (eps vs eps/2: {:.1e})\n",
               name, std::sqrt(den), counted, moved, rel, std::sqrt(spread / den));
    EXPECT_GT(counted, 10000) << name;
    EXPECT_LT(rel, 1e-5) << name;
  }
}

}  // namespace
}  // namespace rowflow::calibration
