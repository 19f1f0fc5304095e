// The blade law: the flat-plate limits, the force always resisting the
// face's motion, no work done by the lift, smoothness in the velocity; and
// in the crew's blade mode the oar's power balance.
#include "solver/body/oar_blade.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <ceres/jet.h>

#include "solver/body/crew.h"

namespace rowflow {
namespace {

TEST(BladeForce, FlatPlateLimits) {
  const BladeLaw law;
  const double theta = 0.3, speed = 2.0;
  const Eigen::Vector2d n(std::cos(theta), std::sin(theta)), e_s(-std::sin(theta), std::cos(theta));
  const double q = 0.5 * law.density_kg_m3 * law.area_m2 * speed * speed;
  // Face-on (alpha = 90 deg): pure drag c_D q against the motion.
  BladeForce f = ComputeBladeForce(law, theta, -speed * n, 1.0);
  EXPECT_NEAR((f.force_N - law.drag_coefficient * q * n).norm(), 0.0, 1e-9 * q);
  EXPECT_NEAR(f.angle_of_attack_rad, M_PI / 2, 1e-12);
  // Edge-on (alpha = 0): no force.
  EXPECT_NEAR(ComputeBladeForce(law, theta, speed * e_s, 1.0).force_N.norm(), 0.0, 1e-9 * q);
  // 45 deg: drag c_D q / 2 along -v, lift c_L q normal to v.
  const Eigen::Vector2d v = speed * (-n + e_s) / std::sqrt(2.0);
  f = ComputeBladeForce(law, theta, v, 1.0);
  const Eigen::Vector2d v_hat = v.normalized();
  EXPECT_NEAR(f.force_N.dot(v_hat), -0.5 * law.drag_coefficient * q, 1e-9 * q);
  EXPECT_NEAR(std::abs(f.force_N.dot(Eigen::Vector2d(-v_hat.y(), v_hat.x()))),
              law.lift_coefficient * q, 1e-9 * q);
  // Immersion scales the force.
  EXPECT_NEAR(ComputeBladeForce(law, theta, v, 0.25).force_N.norm(), 0.25 * f.force_N.norm(),
              1e-12 * q);
}

TEST(BladeForce, ResistsTheFaceMotionAndLiftDoesNoWork) {
  const BladeLaw law;
  for (double theta : {-1.0, -0.2, 0.0, 0.7})
    for (int k = 0; k < 72; ++k) {
      const double a = 2 * M_PI * (k + 0.5) / 72;
      const Eigen::Vector2d v = 1.7 * Eigen::Vector2d(std::cos(a), std::sin(a));
      const Eigen::Vector2d n(std::cos(theta), std::sin(theta));
      const BladeForce f = ComputeBladeForce(law, theta, v, 1.0);
      if (std::abs(v.dot(n)) > 1e-9) {
        EXPECT_LT(f.normal_force_N * v.dot(n), 0) << theta << " " << a;
      }
      // The power of the force is that of the drag alone: -C_D q |v|.
      const double q = 0.5 * law.density_kg_m3 * law.area_m2 * v.squaredNorm();
      const double sin2 = std::pow(v.dot(n) / v.norm(), 2);
      EXPECT_NEAR(f.force_N.dot(v), -law.drag_coefficient * sin2 * q * v.norm(), 1e-9 * q);
    }
}

TEST(BladeForce, SmoothInTheVelocity) {
  // Second differences stay O(h^2) through v_s = 0 and v_n = 0: about
  // |F''| h^2 ~ 1e-6 N here, where a kink would give |F'| h ~ 1e-2 N.
  const BladeLaw law;
  const double theta = 0.4, h = 1e-4;
  const Eigen::Vector2d n(std::cos(theta), std::sin(theta)), e_s(-std::sin(theta), std::cos(theta));
  for (const Eigen::Vector2d& base : {Eigen::Vector2d(1.5 * n), Eigen::Vector2d(1.5 * e_s)})
    for (const Eigen::Vector2d& dir : {n, e_s}) {
      const Eigen::Vector2d fp = ComputeBladeForce(law, theta, base + h * dir, 1).force_N,
                            f0 = ComputeBladeForce(law, theta, base, 1).force_N,
                            fm = ComputeBladeForce(law, theta, base - h * dir, 1).force_N;
      EXPECT_LT((fp - 2 * f0 + fm).norm(), 1e3 * h * h) << base.transpose();
    }
}

TEST(BladeForce, JetDerivativesMatchDifferences) {
  // The law on ceres::Jet: derivatives in theta, v_x, v_y, immersion, area,
  // c_L, c_D at once, against central differences of the double law.
  const BladeLaw law;
  using Jet = ceres::Jet<double, 7>;
  const double x[7] = {0.35, 1.2, -2.1, 0.8, law.area_m2, law.lift_coefficient, law.drag_coefficient};
  auto eval = [&](const double* p) {
    return BladeForceLaw<double>(p[4], p[5], p[6], law.density_kg_m3, p[0],
                                 Eigen::Vector2d(p[1], p[2]), p[3]);
  };
  Jet j[7];
  for (int k = 0; k < 7; ++k) j[k] = Jet(x[k], k);
  const Eigen::Matrix<Jet, 2, 1> f = BladeForceLaw<Jet>(
      j[4], j[5], j[6], law.density_kg_m3, j[0], Eigen::Matrix<Jet, 2, 1>(j[1], j[2]), j[3]);
  EXPECT_NEAR(f[0].a, eval(x).x(), 1e-12 * std::abs(f[0].a));
  for (int k = 0; k < 7; ++k) {
    double p[7], m[7];
    std::copy(x, x + 7, p);
    std::copy(x, x + 7, m);
    const double h = 1e-6 * std::max(std::abs(x[k]), 1.0);
    p[k] += h;
    m[k] -= h;
    const Eigen::Vector2d fd = (eval(p) - eval(m)) / (2 * h);
    for (int c = 0; c < 2; ++c)
      EXPECT_NEAR(f[c].v[k], fd[c], 1e-6 * (std::abs(fd[c]) + 1.0)) << "component " << c << " var " << k;
  }
}

TEST(BladeMode, OarPowerBalanceAndPropulsion) {
  CrewOptions o;
  o.oars.model = "blade";
  RowerBody r;
  o.rowers.push_back(r);
  const Crew crew(o);
  const double speed = 5.0, period = o.stroke.period_s();
  double work = 0, propulsion = 0, losses = 0;
  const int n = 600;
  for (int k = 0; k < n; ++k) {
    const CrewState s = crew.StateAt((k + 0.5) * period / n, speed);
    const RowerOarState& os = s.oars[0];
    // Massless oar: the rower's power goes into propulsion and blade losses.
    EXPECT_NEAR(os.power_W, os.propulsive_force_N * speed + os.blade_loss_W,
                1e-9 * (1 + std::abs(os.power_W)));
    EXPECT_GE(os.blade_loss_W, -1e-9);
    work += os.power_W / n;
    propulsion += os.propulsive_force_N * speed / n;
    losses += os.blade_loss_W / n;
  }
  // Over a cycle the rower's work is split between propulsion and losses,
  // both positive (in the mean: the blade backwaters briefly at the catch).
  EXPECT_GT(work, 0.0);
  EXPECT_GT(losses, 0.0);
  EXPECT_NEAR(propulsion + losses, work, 1e-9 * work);
  EXPECT_GT(propulsion / work, 0.0);
  EXPECT_LT(propulsion / work, 1.0);
  // Blade model with a target power is refused, naming the keys.
  CrewOptions bad = o;
  bad.oars.target_power_W = 400;
  EXPECT_THROW(Crew{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace rowflow
