// Psi's pose derivatives (hull/hull_pose.h) against central differences of
// EvaluatePsi, for every hull shape, at points over the wetted part of the
// footprint of a pitched, sunk pose.
#include "solver/hull/hull_pose.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <memory>

#include "solver/hull/offset_table_hull.h"
#include "solver/hull/racing_shell_hull.h"
#include "solver/hull/semi_ellipsoid_hull.h"

namespace rowflow {
namespace {

void CheckPoseDerivatives(const HullShape& shape, const std::string& name) {
  HullPose pose;
  pose.x_m = 0.3;
  pose.z_m = 0.02;
  pose.pitch_rad = 1.5 * M_PI / 180;
  const Eigen::Vector2d lo = shape.footprint_min_m(), hi = shape.footprint_max_m();
  const double h = 1e-6;
  double worst_psi = 0, worst_slope = 0;
  int checked = 0;
  for (int i = 1; i < 12; ++i)
    for (int j = 1; j < 6; ++j) {
      const double x = pose.x_m + lo.x() + (hi.x() - lo.x()) * i / 12.0;
      const double y = pose.y_m + lo.y() + (hi.y() - lo.y()) * j / 6.0;
      const PsiPoseDerivatives d = EvaluatePsiPoseDerivatives(shape, pose, x, y);
      // Away from the deck edge (where the slope caps) and the footprint's end.
      if (d.psi_m > pose.z_m - 0.02 * shape.max_depth_m() || d.gradient.norm() > 3) continue;
      ++checked;
      for (int a = 0; a < 3; ++a) {
        HullPose plus = pose, minus = pose;
        double* pp = a == 0 ? &plus.x_m : a == 1 ? &plus.z_m : &plus.pitch_rad;
        double* pm = a == 0 ? &minus.x_m : a == 1 ? &minus.z_m : &minus.pitch_rad;
        *pp += h;
        *pm -= h;
        Eigen::Vector2d gp, gm;
        const double fp = EvaluatePsi(shape, plus, x, y, &gp), fm = EvaluatePsi(shape, minus, x, y, &gm);
        const double dpsi = (fp - fm) / (2 * h);
        const Eigen::Vector2d dslope = (gp - gm) / (2 * h);
        worst_psi = std::max(worst_psi, std::abs(dpsi - d.dpsi_dpose[a]) / (1 + std::abs(dpsi)));
        worst_slope = std::max(
            worst_slope, (dslope - d.dgradient_dpose.col(a)).norm() / (1 + dslope.norm()));
      }
    }
  fmt::print("{}: {} points, largest error of dPsi/dpose {:.2e}, of dgrad/dpose {:.2e}\n", name,
             checked, worst_psi, worst_slope);
  EXPECT_GT(checked, 10) << name;
  EXPECT_LT(worst_psi, 1e-7) << name;
  EXPECT_LT(worst_slope, 1e-6) << name;
}

TEST(PsiPoseDerivatives, MatchDifferencesForEveryShape) {
  CheckPoseDerivatives(SemiEllipsoidHull(6.0, 0.8, 0.6), "semi_ellipsoid");
  CheckPoseDerivatives(RacingShellHull::Quad(), "racing_shell quad");
  CheckPoseDerivatives(
      OffsetTableHull({{0.0, 0.10, 0.10}, {2.0, 0.40, 0.30}, {5.0, 0.30, 0.25}, {6.0, 0.05, 0.05}}),
      "offset_table");
}

}  // namespace
}  // namespace rowflow
