// The crew with dynamic oars at a given boat speed: the drive ends at the
// finish angle, sooner when the boat is faster; catches fall on the stroke
// rate's times at the catch angle; the body moves without jumps through the
// catch and the finish; the state survives packing.
#include "solver/body/crew_drive.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rowflow {
namespace {

CrewOptions Single() {
  CrewOptions o;
  o.stroke.stroke_rate_spm = 32;
  o.oars.model = "dynamic";
  o.oars.peak_handle_force_N = 300;
  o.rowers.push_back(RowerBody());
  return o;
}

struct Drive {
  double drive_time_s = 0, finish_angle_rad = 0, max_segment_speed_m_s = 0;
  std::vector<double> catch_times_s;
};

// Steps the crew over `strokes` cycles at constant boat speed u.
Drive RunAt(const CrewOptions& o, double u, int strokes, double dt) {
  const Crew crew(o);
  const CrewDrive cd(crew);
  CrewDriveState s = cd.Initial(dt);
  Drive d;
  const int n = static_cast<int>(std::lround(strokes * crew.period_s() / dt));
  double drive_started = 0;
  for (int k = 0; k < n; ++k) {
    CrewDriveStep step;
    cd.Advance(s, k * dt, dt, u, &step);
    if (step.rowers[0].in_drive && !s.rowers[0].in_drive) {
      d.catch_times_s.push_back(step.rowers[0].catch_time_s);
      drive_started = step.rowers[0].catch_time_s;
    }
    if (!step.rowers[0].in_drive && s.rowers[0].in_drive) {
      d.drive_time_s = step.rowers[0].finish_time_s - drive_started;
      d.finish_angle_rad = step.rowers[0].theta_rad;
    }
    for (size_t j = 0; j < step.masses.size(); ++j)
      d.max_segment_speed_m_s = std::max(
          d.max_segment_speed_m_s, (step.masses[j].position_m - s.masses[j].position_m).norm() / dt);
    s.rowers = step.rowers;
    s.masses_old = s.masses;
    s.masses = step.masses;
  }
  return d;
}

TEST(CrewDrive, TheWaterSetsTheDriveTime) {
  const CrewOptions o = Single();
  const double dt = 60.0 / 32 / 600;
  const Drive slow = RunAt(o, 4.0, 3, dt), fast = RunAt(o, 5.0, 3, dt);
  EXPECT_GT(slow.drive_time_s, fast.drive_time_s);
  // Drive time at a fixed handle force scales about as 1 / (boat speed +
  // slip): between the ratio of the speeds and 1.
  EXPECT_LT(slow.drive_time_s / fast.drive_time_s, 5.0 / 4.0);
  EXPECT_GT(slow.drive_time_s / fast.drive_time_s, 1.05);
  // Catches every period, at the stroke rate's times.
  const double period = 60.0 / 32;
  ASSERT_GE(slow.catch_times_s.size(), 2u);
  for (size_t k = 0; k < slow.catch_times_s.size(); ++k)
    EXPECT_NEAR(slow.catch_times_s[k], k * period, 1e-12);
}

TEST(CrewDrive, DriveEndsAtTheFinishAngleWithoutJumps) {
  const CrewOptions o = Single();
  const Crew crew(o);
  const CrewDrive cd(crew);
  const double dt = 60.0 / 32 / 1200;
  const Drive d = RunAt(o, 4.7, 2, dt);
  // The first step of the recovery is within one step's sweep of theta_f.
  EXPECT_NEAR(d.finish_angle_rad, cd.finish_angle_rad(0), 4.0 * dt);
  EXPECT_GT(cd.finish_angle_rad(0), 0.5);
  // No segment moves faster than a rower can (the catch leaves from rest,
  // the recovery takes the finish speed over); the fastest are the hands
  // early in the recovery, about 5 m/s.
  EXPECT_LT(d.max_segment_speed_m_s, 6.0);
  // Halving the step leaves the speeds bounded: no jump hides in a step.
  EXPECT_NEAR(RunAt(o, 4.7, 2, dt / 2).max_segment_speed_m_s, d.max_segment_speed_m_s,
              0.05 * d.max_segment_speed_m_s);
}

TEST(CrewDrive, StatePacksAndUnpacks) {
  const CrewOptions o = Single();
  const Crew crew(o);
  const CrewDrive cd(crew);
  CrewDriveState s = cd.Initial(0.01);
  s.rowers[0].half_old.propulsive_force_N = 123.5;
  s.rowers[0].stroke_work_J = 7.25;
  const CrewDriveState back = CrewDriveState::Unpack(s.Pack(), 1);
  EXPECT_EQ(back.Pack(), s.Pack());
  try {
    CrewDriveState::Unpack(s.Pack(), 2);
    FAIL() << "a state of one rower unpacked as two";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("2 rowers"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rowflow
