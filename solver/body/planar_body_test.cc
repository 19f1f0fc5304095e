#include "solver/body/planar_body.h"

#include <gtest/gtest.h>

#include <cmath>

#include "solver/body/crew.h"

namespace rowflow {
namespace {

// A double with its rowers out of time and of different build.
CrewOptions Double() {
  CrewOptions o;
  o.rowers.resize(2);
  o.rowers[0].seat_x_m = 0.8;
  o.rowers[0].mass_kg = 72;
  o.rowers[0].sex = Sex::kFemale;
  o.rowers[1].seat_x_m = -0.7;
  o.rowers[1].phase_offset = 0.08;
  return o;
}

// Invariant of eq. (17): with no water and no oar forces the crew's motion
// moves the boat but not the centre of mass of boat plus crew in surge (to
// round-off); with no gravity either, the pitch motion the crew induces
// conserves angular momentum so the system CoM stays fixed in z as well.
TEST(PlanarBody, CrewMotionLeavesCenterOfMassFixed) {
  const Crew crew(Double());
  BoatMassProperties boat;
  boat.mass_kg = 52;
  boat.pitch_inertia_kg_m2 = 400;
  boat.center_of_mass_m = {0.1, 0.05};
  PlanarBodyOptions opt;
  opt.gravity_m_s2 = 1e-300;  // effectively none (options require > 0)
  const PlanarBody body(boat, {{10.0, {3.0, 0.1}}}, opt);
  const double dt = 0.005;
  Eigen::Vector3d q_old(0, 0, 0), q(0, 0, 0), q_new;
  // Start at rest: q^{-1} = q^0 and the crew moving; the initial momentum is
  // then that of the crew's relative motion, so measure the CoM drift
  // against its initial velocity.
  std::vector<PointMass> c_old = crew.StateAt(-dt).masses, c = crew.StateAt(0).masses, c_new;
  const Eigen::Vector2d com0_old = body.CenterOfMass(q_old, c_old);
  const Eigen::Vector2d com0 = body.CenterOfMass(q, c);
  const Eigen::Vector2d v0 = (com0 - com0_old) / dt;
  double max_drift = 0, max_surge = 0, max_pitch = 0;
  const int steps = static_cast<int>(3 * crew.period_s() / dt);
  for (int n = 0; n < steps; ++n) {
    c_new = crew.StateAt((n + 1) * dt).masses;
    BodyStepInput in;
    in.dt_s = dt;
    in.q_old = q_old;
    in.q = q;
    in.crew_old = &c_old;
    in.crew = &c;
    in.crew_new = &c_new;
    const BodyStepSummary s = body.Solve(in, &q_new);
    ASSERT_TRUE(s.converged) << s.message;
    const Eigen::Vector2d com = body.CenterOfMass(q_new, c_new);
    max_drift = std::max(max_drift, (com - com0 - v0 * (n + 1) * dt).norm());
    max_surge = std::max(max_surge, std::abs(q_new[0]));
    max_pitch = std::max(max_pitch, std::abs(q_new[2]));
    q_old = q;
    q = q_new;
    c_old.swap(c);
    c.swap(c_new);
  }
  EXPECT_GT(max_surge, 0.1);   // the boat moves (m)...
  EXPECT_GT(max_pitch, 1e-3);  // ...and pitches (rad)
  // ...the centre of mass does not: round-off over 900 steps of a 5 m boat
  // is about 900 * 2.2e-16 * 5 m = 1e-12 m (an O(dt^2) scheme error would
  // be millimetres).
  EXPECT_LT(max_drift, 1e-11);
}

// A fixed-axis check of the integrator: a point mass on a linear spring
// (the implicit callback) oscillates at sqrt(k/m) with no numerical damping.
TEST(PlanarBody, ImplicitSpringHasTheRightPeriodAndNoDamping) {
  BoatMassProperties boat;
  boat.mass_kg = 100;
  PlanarBodyOptions opt;
  opt.surge_free = opt.pitch_free = false;
  opt.gravity_m_s2 = 1e-300;
  const PlanarBody body(boat, {}, opt);
  const double k = 4e4, omega = std::sqrt(k / 100), dt = 0.02;  // omega dt = 0.4
  std::vector<PointMass> none;
  Eigen::Vector3d q_old(0, 0.1 * std::cos(-omega * dt), 0), q(0, 0.1, 0), q_new;
  double amp = 0;
  std::vector<double> peaks;
  double prev2 = q_old[1], prev = q[1];
  for (int n = 0; n < 2000; ++n) {
    BodyStepInput in;
    in.dt_s = dt;
    in.q_old = q_old;
    in.q = q;
    in.crew_old = in.crew = in.crew_new = &none;
    in.position_wrench = [&](const Eigen::Vector3d& qq) {
      Wrench w;
      w.force_N.y() = -k * qq[1];
      return w;
    };
    ASSERT_TRUE(body.Solve(in, &q_new).converged);
    if (prev > prev2 && prev > q_new[1]) {
      peaks.push_back(n * dt);
      amp = prev;
    }
    prev2 = prev;
    prev = q_new[1];
    q_old = q;
    q = q_new;
  }
  ASSERT_GT(peaks.size(), 10u);
  const double period = (peaks.back() - peaks.front()) / (peaks.size() - 1);
  // Average-acceleration period error: omega_h dt = 2 atan(omega dt / 2).
  const double expected = 2 * M_PI * dt / (2 * std::atan(omega * dt / 2));
  EXPECT_NEAR(period, expected, dt);
  EXPECT_NEAR(amp, 0.1, 2e-3);  // no decay over ~ 60 periods
}

}  // namespace
}  // namespace rowflow
