// The boat's track (optimize/calibration/boat_track.h): the reader's
// checks, the sampling between levels with its time rate, and the track's
// tangent from a tangent sweep against central differences of whole runs.
#include "optimize/calibration/boat_track.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "adjoint/scull_sweep.h"
#include "optimize/calibration/observation_operator.h"
#include "solver/model/scull_run.h"
#include "tests/test_support.h"

namespace rowflow::calibration {
namespace {

const auto Write = testing::WriteTempFile;

TEST(BoatTrack, ReadsTheColumnsAndRefusesATimeThatGoesBack) {
  const BoatTrack t = ReadBoatTrack(
      Write("rowflow_track_ok.csv", "time_s,surge_m,heave_m,pitch_rad\n0.0,1.0,0.01,0.001\n0.1,1.5,0.02,0.002\n"));
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t.surge_m[1], 1.5);
  EXPECT_EQ(t.pitch_rad[0], 0.001);
  try {
    ReadBoatTrack(Write("rowflow_track_back.csv", "time_s,surge_m,heave_m,pitch_rad\n0.1,0,0,0\n0.1,0,0,0\n"));
    ADD_FAILURE() << "a repeated time was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rowflow_track_back.csv:3: column time_s"), std::string::npos) << e.what();
  }
  try {
    ReadBoatTrack(Write("rowflow_track_nopitch.csv", "time_s,surge_m,heave_m\n0,0,0\n0.1,0,0\n"));
    ADD_FAILURE() << "a track without pitch was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("column pitch_rad: missing in the header of the boat track"),
              std::string::npos)
        << e.what();
  }
}

// Linear in time between levels: values, tangents and the rate (the
// derivative with respect to the time offset) exactly so, the last sample
// at the last level taking the last interval's rate.
TEST(BoatTrack, SamplesBetweenLevelsWithItsRate) {
  BoatTrack t{{0.05, 0.15, 0.2}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  TrackObservation obs(t);
  obs.set_time_offset_s(0.0);
  const Eigen::Vector3d q0(1.0, 0.1, 0.01), q1(2.0, 0.3, 0.02), q2(2.5, 0.2, 0.0);
  const Eigen::Vector3d d0(1, 2, 3), d1(3, 2, 1), d2(0, 0, 0);
  obs.Begin();
  obs.AddLevel(0.0, q0, &d0);
  obs.AddLevel(0.1, q1, &d1);
  obs.AddLevel(0.2, q2, &d2);
  obs.Finish();
  EXPECT_NEAR(obs.values()[0], 1.5, 1e-14);   // surge at 0.05
  EXPECT_NEAR(obs.values()[4], 0.25, 1e-14);  // heave at 0.15
  EXPECT_NEAR(obs.tangent()[2], 2.0, 1e-14);  // pitch's tangent at 0.05
  EXPECT_NEAR(obs.rate()[0], 10.0, 1e-12);    // surge rate in the first interval, m/s
  EXPECT_NEAR(obs.values()[6], 2.5, 1e-14);   // the last sample, at the last level
  EXPECT_NEAR(obs.rate()[6], 5.0, 1e-12);     // with the last interval's rate
  // Shifted by the offset: the model's time of a sample is t + tau.
  obs.set_time_offset_s(0.02);
  obs.Begin();
  obs.AddLevel(0.0, q0);
  obs.AddLevel(0.1, q1);
  obs.AddLevel(0.2, q2);
  obs.Finish();
  EXPECT_NEAR(obs.values()[0], 1.7, 1e-14);
  EXPECT_TRUE(std::isnan(obs.values()[6]));  // 0.22 s is past the run
}

// The track's tangent through a tangent sweep (d q of the scull state)
// against central differences of whole runs, per unit of the friction
// line's a and the oars' force scale; the time rate against differences of
// the offset.
TEST(BoatTrack, TangentAndRateMatchDifferencesOfWholeRuns) {
  const CaseConfig config = testing::CiQuadDerivativeCase(true);
  ScullModel model(config);
  const double period = config.scull->crew.stroke.period_s();
  BoatTrack t;
  for (double s = 0.07; s < period - 0.05; s += 0.1) {  // between levels (every period / 30)
    t.time_s.push_back(s);
    t.surge_m.push_back(0);
    t.heave_m.push_back(0);
    t.pitch_rad.push_back(0);
  }
  TrackObservation obs(t);
  const FlowCase& fc = *model.flow_case();
  WaveFrames none;
  none.frame = "boat_fixed";
  none.time_s = {0.1};
  none.x_m = {0.0};
  none.y_m = {2.5};
  none.eta_m = {0.0};
  ObservationOperator op(fc.mesh(), fc.step().locator(), none, true, config.motion.x0_m);
  auto run = [&](const CaseConfig& c, double tau) {
    ScullModel m(c);
    obs.set_time_offset_s(tau);
    EXPECT_TRUE(ObserveScullRun(m, &op, &obs).ok());
    return Eigen::VectorXd(obs.values());
  };
  // The rate.
  const double h = 1e-5;
  const Eigen::VectorXd r0 = (run(config, 0.0), obs.rate());
  const Eigen::VectorXd fd_rate = (run(config, h) - run(config, -h)) / (2 * h);
  const double rate_error = (fd_rate - r0).norm() / r0.norm();
  fmt::print("track rate: |FD - rate| / |rate| = {:.2e} over {} samples\n", rate_error, t.size());
  EXPECT_LT(rate_error, 1e-6);  // exact: linear in time within an interval

  const ScullState start = model.InitialState();
  const adjoint::Objective objective = adjoint::Objective::Parse("mean_speed_m_s");
  adjoint::ScullStepLinearization shape(model);
  for (const std::string name : {"ittc_a", "oar_force_scale"}) {
    adjoint::ScullParameterVector dp;
    if (name == "ittc_a") dp.ittc_a = config.scull->drag.ittc_a;
    if (name == "oar_force_scale") dp.oar_force_scale = 1.0;
    obs.set_time_offset_s(0.0);
    obs.Begin();
    const Eigen::Vector3d zero3 = Eigen::Vector3d::Zero();
    obs.AddLevel(start.time_s, Eigen::Vector3d(start.q[0], start.q[1], start.q[2]), &zero3);
    const adjoint::SweepResult tan = adjoint::TangentSweep(
        model, start, shape.Zero(), dp, objective, [&](int, const ScullState& after, const adjoint::ScullStateVector& d) {
          const Eigen::Vector3d dq(d.q[0], d.q[1], d.q[2]);
          obs.AddLevel(after.time_s, Eigen::Vector3d(after.q[0], after.q[1], after.q[2]), &dq);
        });
    ASSERT_TRUE(tan.ok) << tan.message;
    obs.Finish();
    const Eigen::VectorXd jac = obs.tangent();
    auto at = [&](double e) {
      CaseConfig c = config;
      c.scull->drag.ittc_a += e * dp.ittc_a;
      c.scull->crew.oars.target_power_W *= 1 + e * dp.oar_force_scale;
      return run(c, 0.0);
    };
    const double eps = 1e-4;
    const Eigen::VectorXd d1 = (at(eps) - at(-eps)) / (2 * eps), d2 = (at(eps / 2) - at(-eps / 2)) / eps;
    const Eigen::VectorXd ex = (4 * d2 - d1) / 3;
    for (int c = 0; c < 3; ++c) {
      double num = 0, den = 0;
      for (Eigen::Index k = c; k < jac.size(); k += 3) {
        num += (ex[k] - jac[k]) * (ex[k] - jac[k]);
        den += jac[k] * jac[k];
      }
      const double rel = std::sqrt(num / den);
      fmt::print("d {} / d {:<16}: |J| = {:.3e}, |FD - tangent| / |tangent| = {:.2e}\n",
                 c == 0 ? "surge" : c == 1 ? "heave" : "pitch", name, std::sqrt(den), rel);
      EXPECT_LT(rel, 1e-5) << name << " component " << c;
    }
  }
}

}  // namespace
}  // namespace rowflow::calibration
