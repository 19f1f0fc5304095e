#include "solver/body/crew.h"

#include <gtest/gtest.h>

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace rowflow {
namespace {

CrewOptions Quad() {
  CrewOptions o;
  for (int i = 0; i < 4; ++i) {
    RowerBody r;
    r.seat_x_m = 2.5 - 1.45 * i;
    o.rowers.push_back(r);
  }
  return o;
}

TEST(StrokeCycle, PeriodicAndContinuous) {
  const CrewOptions o = Quad();
  const StrokeCycle c(o.stroke, o.mounting, o.rowers[0]);
  const double period = o.stroke.period_s();
  for (double t : {0.0, 0.3, 0.9}) {
    const RowerPose a = c.PoseAt(t), b = c.PoseAt(t + period);
    for (int k = 0; k < kNumSegments; ++k)
      EXPECT_LT((a.segment_m[k] - b.segment_m[k]).norm(), 1e-12);
  }
  // No jumps: the largest change over 1e-4 s is bounded by a few m/s.
  double max_speed = 0;
  for (int i = 0; i < 15000; ++i) {
    const double t = i * 1e-4;
    const RowerPose a = c.PoseAt(t), b = c.PoseAt(t + 1e-4);
    for (int k = 0; k < kNumSegments; ++k)
      max_speed = std::max(max_speed, (b.segment_m[k] - a.segment_m[k]).norm() / 1e-4);
  }
  EXPECT_LT(max_speed, 5.0);
  EXPECT_GT(max_speed, 0.5);
}

TEST(StrokeCycle, DriveMovesSeatAndHandsTowardTheBow) {
  const CrewOptions o = Quad();
  const StrokeCycle c(o.stroke, o.mounting, o.rowers[1]);
  const double finish = o.stroke.drive_fraction * o.stroke.period_s();
  const RowerPose at_catch = c.PoseAt(0.0), at_finish = c.PoseAt(finish);
  const int thigh = static_cast<int>(Segment::kThighs);
  EXPECT_GT(at_finish.segment_m[thigh].x(), at_catch.segment_m[thigh].x());
  EXPECT_GT(at_finish.hands_m.x() - at_catch.hands_m.x(), 1.2);  // handle travel, m
  EXPECT_TRUE(at_catch.drive);
  EXPECT_FALSE(c.PoseAt(finish + 0.01).drive);
}

TEST(Crew, OarAngleRangeAndPowerScaling) {
  CrewOptions o = Quad();
  o.oars.target_power_W = 500.0;
  const Crew crew(o);
  const double period = crew.period_s();
  // Mean power over a cycle, trapezoid on a fine grid, equals the target.
  double work = 0, theta_min = 1, theta_max = -1;
  const int n = 6000;
  for (int k = 0; k < n; ++k) {
    const CrewState s = crew.StateAt(period * (k + 0.5) / n);
    work += s.oars[0].power_W * period / n;
    theta_min = std::min(theta_min, s.oars[0].oar_angle_rad);
    theta_max = std::max(theta_max, s.oars[0].oar_angle_rad);
  }
  EXPECT_NEAR(work / period, 500.0, 0.5);
  EXPECT_NEAR(theta_min * 180 / M_PI, -60.0, 0.01);
  EXPECT_GT(theta_max * 180 / M_PI, 35.0);  // sculling finish angle
  EXPECT_LT(theta_max * 180 / M_PI, 60.0);
  EXPECT_GT(crew.peak_handle_force_N(), 200.0);
  EXPECT_LT(crew.peak_handle_force_N(), 600.0);
}

TEST(Crew, SegmentMassesAddUpToTheCrew) {
  const Crew crew(Quad());
  double m = 0;
  for (const auto& p : crew.StateAt(0.4).masses) m += p.mass_kg;
  EXPECT_NEAR(m, crew.total_mass_kg(), 1e-3 * crew.total_mass_kg());
}

TEST(Crew, HandsBeyondTheInboardAreRejected) {
  CrewOptions o = Quad();
  o.oars.inboard_m = 0.6;
  try {
    Crew c(o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("inboard"), std::string::npos);
  }
}

// The parametric cycle of one rower (seat reference 0) sampled into the
// measured-kinematics CSV format at `samples` phases.
std::string WriteSampledCycle(const CrewOptions& o, int samples) {
  RowerBody body = o.rowers[0];
  body.seat_x_m = 0.0;
  body.phase_offset = 0.0;
  const StrokeCycle c(o.stroke, o.mounting, body);
  const auto path = std::filesystem::temp_directory_path() /
                    fmt::format("rowflow_crew_test_kinematics_{}.csv", ::getpid());
  std::ofstream f(path);
  f << "phase";
  for (int k = 0; k < kNumSegments; ++k)
    f << "," << SegmentName(static_cast<Segment>(k)) << "_x_m,"
      << SegmentName(static_cast<Segment>(k)) << "_z_m";
  f << "\n";
  for (int i = 0; i < samples; ++i) {
    const double phase = double(i) / samples;
    const RowerPose p = c.PoseAt(phase * o.stroke.period_s());
    f << fmt::format("{:.17g}", phase);
    for (const auto& s : p.segment_m) f << fmt::format(",{:.17g},{:.17g}", s.x(), s.y());
    f << "\n";
  }
  return path.string();
}

TEST(Crew, MeasuredKinematicsReproduceTheParametricCycle) {
  const CrewOptions parametric = Quad();
  CrewOptions measured = parametric;
  measured.stroke.kinematics_csv = WriteSampledCycle(parametric, 400);
  const Crew a(parametric), b(measured);
  std::filesystem::remove(measured.stroke.kinematics_csv);
  double max_gap = 0;
  for (int i = 0; i < 300; ++i) {
    const double t = i * parametric.stroke.period_s() / 300 + 1e-3;
    const CrewState sa = a.StateAt(t), sb = b.StateAt(t);
    ASSERT_EQ(sa.masses.size(), sb.masses.size());
    for (size_t k = 0; k < sa.masses.size(); ++k) {
      EXPECT_DOUBLE_EQ(sa.masses[k].mass_kg, sb.masses[k].mass_kg);
      max_gap = std::max(max_gap, (sa.masses[k].position_m - sb.masses[k].position_m).norm());
    }
  }
  // Measured 3.4e-8 m with 400 samples (the quintic windows are only C2 at
  // their ends, which limits the spline's order there).
  EXPECT_LT(max_gap, 1e-6) << max_gap;
  // Same pins (catch at phase 0), and the power scaling to the same target.
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(a.pin_x_m()[i], b.pin_x_m()[i], 1e-4);
  EXPECT_NEAR(b.peak_handle_force_N(), a.peak_handle_force_N(), 0.01 * a.peak_handle_force_N());
}

TEST(Crew, UnreadableKinematicsNameTheFile) {
  CrewOptions o = Quad();
  o.stroke.kinematics_csv = "/nonexistent/rower.csv";
  try {
    const Crew c(o);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/rower.csv"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rowflow
