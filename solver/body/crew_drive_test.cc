// The crew with dynamic oars at a given boat speed: the drive ends at the
// finish angle, sooner when the boat is faster; catches fall on the stroke
// rate's times at the catch angle; the body moves without jumps through the
// catch and the finish; the state survives packing; one rower's step in
// ceres::Jet carries the derivatives central differences find, at every
// kind of step.
#include "solver/body/crew_drive.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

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

// A state made with one phase offset, continued by a crew with another (a
// study's stored start): the rower's catches follow the new schedule from
// its next stroke on.
TEST(CrewDrive, CatchesFollowTheCrewsPhaseOffsetFromTheNextStroke) {
  CrewOptions o = Single();
  const Crew before(o);
  o.rowers[0].phase_offset = 0.2;
  const Crew after(o);
  const double period = before.period_s(), dt = period / 300;
  const CrewDrive first(before), second(after);
  CrewDriveState s = first.Initial(dt);
  std::vector<double> catches;
  for (int k = 0; k < 1500; ++k) {
    const CrewDrive& cd = k < 330 ? first : second;  // switch in the second stroke's drive
    CrewDriveStep step;
    cd.Advance(s, k * dt, dt, 4.7, &step);
    if (step.rowers[0].in_drive && !s.rowers[0].in_drive) catches.push_back(step.rowers[0].catch_time_s);
    s.rowers = step.rowers;
    s.masses_old = s.masses;
    s.masses = step.masses;
  }
  ASSERT_GE(catches.size(), 4u);
  EXPECT_NEAR(catches[0], 0.0, 1e-12);
  EXPECT_NEAR(catches[1], period, 1e-12);
  // The stroke in progress at the switch keeps its catch; the next ones
  // fall at (k + 0.2) T.
  for (size_t k = 2; k < catches.size(); ++k) EXPECT_NEAR(catches[k], (k + 0.2) * period, 1e-12) << k;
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


// The inputs one rower's step is differentiated in: its state (theta, the
// catch and finish times, the hands' finish speed, the force scale), the
// boat speed, the step's time and length, the period and a body-sequencing
// parameter (stroke.drive_legs_end).
constexpr int kInputs = 10;
const char* const kInputNames[kInputs] = {"theta",  "catch_time", "finish_time", "finish_speed",
                                          "scale",  "u",          "t_n",         "dt",
                                          "period", "legs_end"};
using InputJet = ceres::Jet<double, kInputs>;
// The differences' step in each input (rad, s, s, m/s, N, m/s, s, s, s, 1).
constexpr double kSteps[kInputs] = {1e-5, 1e-6, 1e-6, 1e-4, 1e-3, 1e-5, 1e-6, 1e-7, 1e-5, 1e-5};

// One rower's step from `base` with the inputs x (x[k] is added to the
// base value), all its outputs as one vector: the state at t^{n+1}, the
// loads over the step, the segments' positions.
template <typename S>
std::vector<S> StepOutputs(const CrewOptions& o, const RowerDriveState& base, double t_n,
                           double dt, double u, const std::vector<S>& x, bool* in_drive) {
  CrewOptionsT<S> os = o.template Cast<S>();
  os.stroke.drive_legs_end = os.stroke.drive_legs_end + x[9];
  const CrewT<S> crew(os);
  const CrewDriveT<S> drive(crew, S(crew.period_s()) + x[8]);
  RowerDriveStateT<S> r;
  r.in_drive = base.in_drive;
  r.theta_rad = base.theta_rad + x[0];
  r.catch_time_s = base.catch_time_s + x[1];
  r.finish_time_s = base.finish_time_s + x[2];
  r.finish_hands_speed_m_s = base.finish_hands_speed_m_s + x[3];
  r.finish_extension = base.finish_extension.cast<S>();
  r.force_scale_N = base.force_scale_N + x[4];
  RowerDriveStateT<S> after;
  OarLoadsT<S> loads;
  std::vector<PointMassT<S>> masses;
  drive.AdvanceRower(0, r, t_n + x[6], dt + x[7], u + x[5], &after, &loads, &masses);
  *in_drive = after.in_drive;
  std::vector<S> out = {after.theta_rad, after.catch_time_s, after.finish_time_s,
                        after.finish_hands_speed_m_s, after.finish_extension[0],
                        after.finish_extension[1], after.finish_extension[2],
                        loads.handle_force_N, loads.handle_power_W, loads.blade_loss_W,
                        loads.propulsive_force_N, loads.hands_force_x_N, loads.drive_fraction};
  for (const PointMassT<S>& m : masses) {
    out.push_back(m.position_m.x());
    out.push_back(m.position_m.y());
  }
  return out;
}

TEST(CrewDrive, JetStepCarriesTheDerivativesDifferencesFind) {
  const CrewOptions o = Single();
  const Crew crew(o);
  const CrewDrive cd(crew);
  const double dt = crew.period_s() / 300, u = 4.7;
  // The states before each kind of step, from two strokes at constant u.
  struct Case {
    std::string kind;
    RowerDriveState state;
    double t_n = 0;
  };
  std::vector<Case> cases;
  auto keep = [&](const std::string& kind, const RowerDriveState& s, double t) {
    for (const Case& c : cases)
      if (c.kind == kind) return;
    cases.push_back({kind, s, t});
  };
  CrewDriveState s = cd.Initial(dt);
  for (int k = 0; k < 600; ++k) {
    const double t = k * dt;
    CrewDriveStep step;
    cd.Advance(s, t, dt, u, &step);
    const RowerDriveState& a = s.rowers[0];
    const RowerDriveState& b = step.rowers[0];
    const double since_catch = (t - a.catch_time_s) / o.oars.catch_time_s;
    if (!a.in_drive && b.in_drive) keep("catch in the step", a, t);
    if (a.in_drive && since_catch > 0.5 && since_catch < 1.5) keep("oar speeding up", a, t);
    if (a.in_drive && since_catch > 1.2 && since_catch < 1.8) keep("blade burying", a, t);
    if (a.in_drive && since_catch > 4 && b.in_drive) keep("blade buried", a, t);
    if (a.in_drive && !b.in_drive) keep("finish in the step", a, t);
    if (!a.in_drive && !b.in_drive && t > a.finish_time_s + 0.1 && k > 300)
      keep("recovery", a, t);
    s.rowers = step.rowers;
    s.masses_old = s.masses;
    s.masses = step.masses;
  }
  ASSERT_EQ(cases.size(), 6u);
  // Per case, the Jet's derivatives and the extrapolated differences
  // (outputs x inputs).
  std::vector<Eigen::MatrixXd> jet, fd;
  std::vector<Eigen::VectorXd> values;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.kind);
    std::vector<InputJet> xj(kInputs);
    for (int k = 0; k < kInputs; ++k) xj[k] = InputJet(0.0, k);
    bool drive_j = false;
    const std::vector<InputJet> yj = StepOutputs(o, c.state, c.t_n, dt, u, xj, &drive_j);
    jet.emplace_back(yj.size(), kInputs);
    fd.emplace_back(yj.size(), kInputs);
    for (size_t i = 0; i < yj.size(); ++i) jet.back().row(i) = yj[i].v.transpose();
    // Richardson-extrapolated central differences in each input.
    for (int k = 0; k < kInputs; ++k) {
      auto difference = [&](double h) {
        std::vector<double> xp(kInputs, 0.0), xm(kInputs, 0.0);
        xp[k] = h;
        xm[k] = -h;
        bool dp, dm;
        const std::vector<double> yp = StepOutputs(o, c.state, c.t_n, dt, u, xp, &dp);
        const std::vector<double> ym = StepOutputs(o, c.state, c.t_n, dt, u, xm, &dm);
        EXPECT_EQ(dp, drive_j);
        EXPECT_EQ(dm, drive_j);
        Eigen::VectorXd d(yp.size());
        for (size_t i = 0; i < yp.size(); ++i) d[i] = (yp[i] - ym[i]) / (2 * h);
        return d;
      };
      const Eigen::VectorXd d1 = difference(kSteps[k]), d2 = difference(kSteps[k] / 2);
      ASSERT_EQ(d1.size(), static_cast<int>(yj.size()));
      fd.back().col(k) = (4 * d2 - d1) / 3;
    }
    values.emplace_back(yj.size());
    for (size_t i = 0; i < yj.size(); ++i) values.back()[i] = yj[i].a;
  }
  // The differences' own round-off is below 20 eps (|y| + 1 + t_n) / step,
  // |y| an output's largest size over the kinds of step (the loads near the
  // finish are the small differences of the blade's large ones): where the
  // derivative is that small, count it as resolved.
  Eigen::VectorXd largest_value = Eigen::VectorXd::Zero(values[0].size());
  for (const Eigen::VectorXd& v : values)
    if (v.size() == largest_value.size()) largest_value = largest_value.cwiseMax(v.cwiseAbs());
  for (size_t c = 0; c < cases.size(); ++c)
    for (int i = 0; i < fd[c].rows(); ++i)
      for (int k = 0; k < kInputs; ++k) {
        const double y = i < largest_value.size() ? largest_value[i] : std::abs(values[c][i]);
        const double round_off = 20 * 2.2e-16 * (y + 1 + cases[c].t_n) / kSteps[k];
        if (std::abs(jet[c](i, k) - fd[c](i, k)) <= round_off) fd[c](i, k) = jet[c](i, k);
      }
  // Relative 1e-6 of the derivative, or of its largest size over the kinds
  // of step where it vanishes (the loads near the finish).
  Eigen::MatrixXd typical = Eigen::MatrixXd::Zero(fd[0].rows(), kInputs);
  for (const Eigen::MatrixXd& f : fd)
    if (f.rows() == typical.rows()) typical = typical.cwiseMax(f.cwiseAbs());
  double worst = 0;
  for (size_t c = 0; c < cases.size(); ++c) {
    SCOPED_TRACE(cases[c].kind);
    for (int i = 0; i < fd[c].rows(); ++i)
      for (int k = 0; k < kInputs; ++k) {
        const double scale = std::abs(fd[c](i, k)) + 1e-3 * typical(i, k);
        const double err = std::abs(jet[c](i, k) - fd[c](i, k));
        if (scale > 0) worst = std::max(worst, err / scale);
        EXPECT_LE(err, 1e-6 * scale + 1e-300)
            << "output " << i << " in " << kInputNames[k] << ": jet " << jet[c](i, k)
            << ", differences " << fd[c](i, k);
      }
  }
  std::printf("one rower's step in ceres::Jet against differences: worst %.2e (relative)\n", worst);
}

}  // namespace
}  // namespace rowflow
