// Verification 8: refinement study on a smooth problem, the first seiche
// mode eta = a cos(pi x / L) cos(omega t), omega = pi sqrt(g h) / L, of a
// closed channel (linear long waves; a = 0.1 mm keeps the nonlinear terms
// far below the discretization error). Error: the area-weighted L2 norm of
// eta - exact after one period, over a.
//
// Formal order of the scheme: 1. The semi-Lagrangian step (eq. 7) with
// linear interpolation and the explicit flux areas (eta*) are first order
// in time; theta = 0.55 makes the surface step first order too (theta = 0.5
// is second order); the orthogonal-dual space discretization is second
// order on this uniform mesh for the wave terms. Space and time are refined
// together at a fixed ratio dt / dx, and the observed order must reach 1.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "tests/test_support.h"

namespace rowflow {
namespace {

double SeicheError(double spacing_m, double dt_s, double theta) {
  const double length_m = 20.0, depth_m = 3.0, g = 9.81, a = 1e-4;
  const std::unique_ptr<FlowCase> channel =
      testing::ClosedChannel(length_m, 1.0, spacing_m, depth_m, theta, dt_s);
  FlowCase& fc = *channel;
  HullSamples none;
  FlowState s = fc.InitialState(&none);
  const double k = M_PI / length_m;
  testing::SetElevation(fc, &s, [&](double x, double) { return a * std::cos(k * x); });
  const double period_s = 2 * length_m / std::sqrt(g * depth_m);
  const int steps = static_cast<int>(std::lround(period_s / dt_s));
  EXPECT_TRUE(testing::Advance(fc, &s, steps));
  const double t = steps * dt_s, omega = k * std::sqrt(g * depth_m);
  double e2 = 0, area = 0;
  for (int i = 0; i < fc.mesh().num_cells(); ++i) {
    const double x = fc.mesh().cell_centroid(i).x();
    const double d = s.eta_m[i] - a * std::cos(k * x) * std::cos(omega * t);
    e2 += fc.mesh().cell_area_m2(i) * d * d;
    area += fc.mesh().cell_area_m2(i);
  }
  return std::sqrt(e2 / area) / a;
}

TEST(Convergence, SpaceAndTimeTogetherReachFirstOrder) {
  // dt / dx = 0.2 s/m: Courant number sqrt(g h) dt / dx about 1.1.
  const double e1 = SeicheError(0.5, 0.1, 0.55);
  const double e2 = SeicheError(0.25, 0.05, 0.55);
  const double e3 = SeicheError(0.125, 0.025, 0.55);
  const double p12 = std::log2(e1 / e2), p23 = std::log2(e2 / e3);
  fmt::print("seiche errors {:.4e} {:.4e} {:.4e}; observed orders {:.3f} {:.3f}\n", e1, e2, e3,
             p12, p23);
  EXPECT_GT(p23, 0.9);
  EXPECT_GT(p12, 0.9);
}

TEST(Convergence, SpaceAtFixedTimeStepIsSecondOrder) {
  // At fixed dt the spatial error, including the semi-Lagrangian
  // interpolation error that accumulates as h^2 / dt, is second order.
  const double e1 = SeicheError(0.5, 0.01, 0.55), e2 = SeicheError(0.25, 0.01, 0.55),
               e3 = SeicheError(0.125, 0.01, 0.55);
  const double p12 = std::log2(e1 / e2), p23 = std::log2(e2 / e3);
  fmt::print("space at dt = 0.01 s: errors {:.4e} {:.4e} {:.4e}; observed orders {:.3f} {:.3f}\n",
             e1, e2, e3, p12, p23);
  EXPECT_GT(p12, 1.6);
  EXPECT_GT(p23, 1.6);
}

TEST(Convergence, TimeAtFixedMeshIsFirstOrderWhileTimeErrorsDominate) {
  // On a fine mesh the first-order time error dominates at large dt; as dt
  // falls the h^2 / dt interpolation error takes over and the observed rate
  // drops (0.92 then 0.80 measured at h = 0.1 m), which is why the first
  // pair is the one asserted.
  const double e1 = SeicheError(0.1, 0.2, 0.55), e2 = SeicheError(0.1, 0.1, 0.55),
               e3 = SeicheError(0.1, 0.05, 0.55);
  const double p12 = std::log2(e1 / e2), p23 = std::log2(e2 / e3);
  fmt::print("time at h = 0.1 m: errors {:.4e} {:.4e} {:.4e}; observed orders {:.3f} {:.3f}\n",
             e1, e2, e3, p12, p23);
  EXPECT_GT(p12, 0.85);
}

}  // namespace
}  // namespace rowflow
