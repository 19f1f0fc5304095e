#include "solver/hull/semi_ellipsoid_hull.h"

#include <gtest/gtest.h>

#include <cmath>

#include "solver/hull/hull_pose.h"

namespace rowflow {
namespace {

TEST(SemiEllipsoidHull, PaperEquilibriumDraftDisplaces400Kg) {
  // Paper section 4.1: 400 kg floats with the deck plane "0.325 m" above
  // water; the cap of depth 0.275 m holds pi 3 0.4 (d^2/0.6 - d^3/1.08).
  const SemiEllipsoidHull hull;
  const double volume_m3 = hull.DisplacedVolume_m3(0.325);
  const double expected_volume_m3 = 0.4025711;
  EXPECT_NEAR(volume_m3, expected_volume_m3, 1e-7);
  // The generic quadrature agrees with the exact cap volume.
  EXPECT_NEAR(hull.HullShape::DisplacedVolume_m3(0.325), volume_m3, 2e-3 * volume_m3);
}

TEST(HullPose, PsiOfAPitchedHullMatchesTheRotatedSurface) {
  const SemiEllipsoidHull hull;
  HullPose pose{1.0, 0.0, 0.3, 2.0 * M_PI / 180};
  // A body point on the skin maps to a world point where Psi equals its height.
  const double xb = 1.2, yb = 0.1;
  const double r = hull.Depth(xb, yb, nullptr);
  const double c = std::cos(pose.pitch_rad), s = std::sin(pose.pitch_rad);
  const double x = pose.x_m + xb * c - r * s, z = pose.z_m + xb * s + r * c;
  Eigen::Vector2d g;
  EXPECT_NEAR(EvaluatePsi(hull, pose, x, yb, &g), z, 1e-12);
  // Gradient by central differences.
  const double e = 1e-6;
  const double dx = (EvaluatePsi(hull, pose, x + e, yb, nullptr) -
                     EvaluatePsi(hull, pose, x - e, yb, nullptr)) / (2 * e);
  const double dy = (EvaluatePsi(hull, pose, x, yb + e, nullptr) -
                     EvaluatePsi(hull, pose, x, yb - e, nullptr)) / (2 * e);
  EXPECT_NEAR(g.x(), dx, 1e-6);
  EXPECT_NEAR(g.y(), dy, 1e-6);
}

}  // namespace
}  // namespace rowflow
