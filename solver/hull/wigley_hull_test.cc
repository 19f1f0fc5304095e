#include "solver/hull/wigley_hull.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rowflow {
namespace {

TEST(WigleyHull, DepthIsTheParabolicSectionBelowTheWalls) {
  const WigleyHull hull(2.5, 0.25, 0.15625, 0.05);
  // The keel amidships lies T below the design waterline, f + T below the deck.
  EXPECT_NEAR(hull.Depth(0.0, 0.0, nullptr), -0.20625, 1e-15);
  // A point of the skin: x = 0.5 m (xi = 0.4), zeta = -0.5, so
  // y = 0.125 (1 - 0.16)(1 - 0.25) and the depth below the deck f + T / 2.
  const double y = 0.125 * 0.84 * 0.75;
  EXPECT_NEAR(hull.Depth(0.5, y, nullptr), -0.05 - 0.078125, 1e-15);
  EXPECT_NEAR(hull.Depth(0.5, -y, nullptr), -0.05 - 0.078125, 1e-15);
  // Outside the waterplane: the deck.
  EXPECT_EQ(hull.Depth(0.5, 0.11, nullptr), 0.0);
  EXPECT_EQ(hull.Depth(1.26, 0.0, nullptr), 0.0);
}

TEST(WigleyHull, GradientAndItsXDerivativeMatchDifferences) {
  const WigleyHull hull;
  const double e = 1e-6;
  for (const auto& p : {Eigen::Vector2d(0.3, 0.05), Eigen::Vector2d(-0.8, -0.04),
                        Eigen::Vector2d(1.0, 0.01), Eigen::Vector2d(-0.2, 0.1)}) {
    Eigen::Vector2d g, gp, gm;
    hull.Depth(p.x(), p.y(), &g);
    const double dx = (hull.Depth(p.x() + e, p.y(), nullptr) - hull.Depth(p.x() - e, p.y(), nullptr)) / (2 * e);
    const double dy = (hull.Depth(p.x(), p.y() + e, nullptr) - hull.Depth(p.x(), p.y() - e, nullptr)) / (2 * e);
    EXPECT_NEAR(g.x(), dx, 1e-7 * (1 + std::abs(dx))) << p.transpose();
    EXPECT_NEAR(g.y(), dy, 1e-7 * (1 + std::abs(dy))) << p.transpose();
    hull.Depth(p.x() + e, p.y(), &gp);
    hull.Depth(p.x() - e, p.y(), &gm);
    const Eigen::Vector2d gxx = (gp - gm) / (2 * e);
    const Eigen::Vector2d jet = hull.GradientDx(p.x(), p.y());
    EXPECT_NEAR(jet.x(), gxx.x(), 1e-5 * (1 + std::abs(gxx.x()))) << p.transpose();
    EXPECT_NEAR(jet.y(), gxx.y(), 1e-5 * (1 + std::abs(gxx.y()))) << p.transpose();
  }
}

TEST(WigleyHull, DisplacedVolumeIsExactAndAgreesWithQuadrature) {
  const double L = 2.5, B = 0.25, T = 0.15625, f = 0.078125;
  const WigleyHull hull(L, B, T, f);
  // At the design waterline: (4/9) B L T.
  EXPECT_NEAR(hull.DisplacedVolume_m3(f), 4.0 / 9.0 * B * L * T, 1e-15);
  // Deeper (walls wetted) and shallower (part of the body), against the
  // generic midpoint rule on the depth function.
  for (const double freeboard : {0.03, f, 0.12, 0.2}) {
    const double exact = hull.DisplacedVolume_m3(freeboard);
    EXPECT_NEAR(hull.HullShape::DisplacedVolume_m3(freeboard), exact, 4e-3 * exact) << freeboard;
  }
  // Continuous through the design waterline.
  EXPECT_NEAR(hull.DisplacedVolume_m3(f - 1e-9), hull.DisplacedVolume_m3(f + 1e-9), 1e-9);
}

TEST(WigleyHull, DesignWettedAreaOfTheStandardForm) {
  // L / B = 10, L / T = 16: S = 0.1488 L^2 (the area the cooperative
  // Wigley experiments quote their coefficients on).
  const WigleyHull unit(1.0, 0.1, 0.0625, 0.03);
  EXPECT_NEAR(*unit.DesignWettedArea_m2(), 0.1488, 1e-4);
  // Independent check: a midpoint rule on the same parametric skin.
  const int n = 800;
  double s = 0.0;
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k) {
      const double xi = -1.0 + (i + 0.5) * 2.0 / n, zeta = -1.0 + (k + 0.5) / n;
      const double b = 0.05 * (1 - xi * xi), y_x = -0.2 * xi * (1 - zeta * zeta),
                   y_z = -2.0 * b * zeta / 0.0625;
      s += std::sqrt(1 + y_x * y_x + y_z * y_z);
    }
  s *= 2.0 * (1.0 / n) * (0.0625 / n);
  EXPECT_NEAR(*unit.DesignWettedArea_m2(), s, 1e-6);
  // Scales as L^2 at fixed proportions.
  const WigleyHull standard;
  EXPECT_NEAR(*standard.DesignWettedArea_m2(), 6.25 * *unit.DesignWettedArea_m2(), 1e-12);
}

TEST(WigleyHull, RejectsNonPositiveDimensions) {
  EXPECT_THROW(WigleyHull(0.0, 0.25, 0.15, 0.05), std::invalid_argument);
  EXPECT_THROW(WigleyHull(2.5, 0.25, -0.1, 0.05), std::invalid_argument);
  EXPECT_THROW(WigleyHull(2.5, 0.25, 0.15, -0.01), std::invalid_argument);
}

}  // namespace
}  // namespace rowflow
