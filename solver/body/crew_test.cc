#include "solver/body/crew.h"

#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace rowflow
