#include "solver/hull/hull_hydrostatics.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "solver/hull/racing_shell_hull.h"
#include "solver/hull/semi_ellipsoid_hull.h"

namespace rowflow {
namespace {

constexpr double kRho_kg_m3 = 1000.0, kG_m_s2 = 9.81;

HullPose Pose(double deck_height_m, double pitch_rad) {
  HullPose pose;
  pose.z_m = deck_height_m;
  pose.pitch_rad = pitch_rad;
  return pose;
}

TEST(HullHydrostatics, SemiEllipsoidVolumeConvergesToTheExactCap) {
  const SemiEllipsoidHull hull;  // 6 m x 0.8 m x 0.6 m
  const double freeboard_m = 0.325;
  const double exact_m3 = hull.DisplacedVolume_m3(freeboard_m);
  const HydrostaticState level =
      HullHydrostatics(hull).Evaluate(Pose(freeboard_m, 0.0), kRho_kg_m3, kG_m_s2);
  EXPECT_NEAR(level.displaced_volume_m3, exact_m3, 1e-3 * exact_m3);
  EXPECT_NEAR(level.heave_force_N, kRho_kg_m3 * kG_m_s2 * level.displaced_volume_m3, 1e-9);

  // Observed order (least-squares slope of log error against log column
  // size, 200 x 16 to 1600 x 128 columns): 2.4 with the smoothed waterline
  // columns (relative errors -5.1e-4, -3.9e-5, 2.7e-5, 2.4e-6; 2.9 before
  // the smoothing); the errors change sign, as the waterline cuts the
  // columns at varying fractions.
  std::vector<double> log_h, log_error;
  for (int k = 1; k <= 8; k *= 2) {
    HullHydrostatics::Options options;
    options.columns_along_x = 200 * k;
    options.columns_along_y = 16 * k;
    const HydrostaticState s =
        HullHydrostatics(hull, options).Evaluate(Pose(freeboard_m, 0.0), kRho_kg_m3, kG_m_s2);
    log_h.push_back(std::log(1.0 / k));
    log_error.push_back(std::log(std::abs(s.displaced_volume_m3 / exact_m3 - 1.0)));
  }
  const double n = log_h.size();
  double mean_h = 0, mean_e = 0;
  for (size_t i = 0; i < log_h.size(); ++i) mean_h += log_h[i] / n, mean_e += log_error[i] / n;
  double sxy = 0, sxx = 0;
  for (size_t i = 0; i < log_h.size(); ++i) {
    sxy += (log_h[i] - mean_h) * (log_error[i] - mean_e);
    sxx += (log_h[i] - mean_h) * (log_h[i] - mean_h);
  }
  EXPECT_GT(sxy / sxx, 2.0);
}

TEST(HullHydrostatics, PaperEquilibriumOf400Kg) {
  const HullHydrostatics hydrostatics{SemiEllipsoidHull()};
  const HydrostaticEquilibrium eq = hydrostatics.FindEquilibrium(400.0, 0.0, kRho_kg_m3, kG_m_s2);
  ASSERT_EQ(eq.termination, HydrostaticEquilibrium::Termination::kConverged) << eq.message;
  const double expected_deck_height_m = 0.3260;
  EXPECT_NEAR(eq.deck_height_m, expected_deck_height_m, 1e-3);
  EXPECT_NEAR(eq.pitch_rad, 0.0, 1e-12);
  EXPECT_NEAR(eq.state.heave_force_N, 400.0 * kG_m_s2, 1e-8 * 400.0 * kG_m_s2);
}

TEST(HullHydrostatics, MovingTheCentreOfMassForwardPitchesTheBowDown) {
  const HullHydrostatics hydrostatics{SemiEllipsoidHull()};
  const double x_com_m = 0.3;
  const HydrostaticEquilibrium eq =
      hydrostatics.FindEquilibrium(400.0, x_com_m, kRho_kg_m3, kG_m_s2);
  ASSERT_EQ(eq.termination, HydrostaticEquilibrium::Termination::kConverged) << eq.message;
  EXPECT_LT(eq.pitch_rad, 0.0);
  EXPECT_NEAR(eq.state.center_of_buoyancy_x_m, x_com_m, 1e-9);
  EXPECT_NEAR(eq.state.displaced_volume_m3, 0.4, 1e-10);
}

TEST(HullHydrostatics, DerivativesMatchFiniteDifferences) {
  const RacingShellHull single = RacingShellHull::EmpacherSingle();
  const SemiEllipsoidHull ellipsoid;
  const std::vector<std::pair<const HullShape*, HullPose>> cases = {{&ellipsoid, Pose(0.3, 0.01)},
                                                                    {&single, Pose(0.1, -0.004)}};
  for (const auto& [shape, pose] : cases) {
    const HullHydrostatics hydrostatics(*shape);
    const auto at = [&](double dz, double dphi) {
      return hydrostatics.Evaluate(Pose(pose.z_m + dz, pose.pitch_rad + dphi), kRho_kg_m3, kG_m_s2);
    };
    const HydrostaticState s = at(0, 0);
    // Steps small against the pose, large against round-off. The sums are
    // piecewise linear: a step that wets a column would shift a difference
    // quotient by about one column's share (5e-5 relative); at these poses
    // none does, and the quotients agree to ~1e-8.
    const double ez = 1e-6, ep = 1e-7;
    const HydrostaticState zp = at(ez, 0), zm = at(-ez, 0), pp = at(0, ep), pm = at(0, -ep);
    const double scale_force = std::abs(s.dforce_dz_N_per_m);
    const double scale_moment = std::abs(s.dmoment_dpitch_Nm_per_rad);
    SCOPED_TRACE(shape->name());
    EXPECT_NEAR(s.dforce_dz_N_per_m, (zp.heave_force_N - zm.heave_force_N) / (2 * ez),
                1e-6 * scale_force);
    EXPECT_NEAR(s.dforce_dpitch_N_per_rad, (pp.heave_force_N - pm.heave_force_N) / (2 * ep),
                1e-6 * std::sqrt(scale_force * scale_moment));
    EXPECT_NEAR(s.dmoment_dz_N, (zp.pitch_moment_Nm - zm.pitch_moment_Nm) / (2 * ez),
                1e-6 * std::sqrt(scale_force * scale_moment));
    EXPECT_NEAR(s.dmoment_dpitch_Nm_per_rad, (pp.pitch_moment_Nm - pm.pitch_moment_Nm) / (2 * ep),
                1e-6 * scale_moment);
    EXPECT_NEAR(s.dforce_dz_N_per_m, -kRho_kg_m3 * kG_m_s2 * s.waterplane_area_m2, 1e-9);
  }
}

TEST(HullHydrostatics, SemiEllipsoidWettedAreaAtHalfImmersion) {
  // The skin below z_b = -H/2 by the parametric surface x = a sin(t) cos(u),
  // y = b sin(t) sin(u), z = -c cos(t), t < acos(1/2): midpoint rule,
  // 4000 x 16000 points, converged to 1e-7.
  const double expected_wetted_area_m2 = 3.819408;
  const HydrostaticState s =
      HullHydrostatics(SemiEllipsoidHull()).Evaluate(Pose(0.3, 0.0), kRho_kg_m3, kG_m_s2);
  EXPECT_NEAR(s.wetted_area_m2, expected_wetted_area_m2, 0.01 * expected_wetted_area_m2);
  // Exact waterplane: the ellipse of semi-axes a, b scaled by sqrt(1 - 1/4).
  EXPECT_NEAR(s.waterplane_area_m2, M_PI * 3.0 * 0.4 * 0.75, 2e-3 * M_PI * 3.0 * 0.4 * 0.75);
}

TEST(HullHydrostatics, FittedShellsFloatAtTheirDesignWaterline) {
  for (const RacingShellHull& hull :
       {RacingShellHull::EmpacherSingle(), RacingShellHull::Quad(), RacingShellHull::Eight()}) {
    const HullHydrostatics hydrostatics(hull);
    const double design_mass_kg = kRho_kg_m3 * hull.dimensions().displaced_volume_m3;
    const HydrostaticEquilibrium eq =
        hydrostatics.FindEquilibrium(design_mass_kg, 0.0, kRho_kg_m3, kG_m_s2);
    ASSERT_EQ(eq.termination, HydrostaticEquilibrium::Termination::kConverged) << eq.message;
    EXPECT_NEAR(eq.deck_height_m, hull.design_freeboard_m(), 1e-4);
    const HydrostaticState s =
        hydrostatics.Evaluate(Pose(hull.design_freeboard_m(), 0.0), kRho_kg_m3, kG_m_s2);
    fmt::print(
        "racing shell V {} m^3: wetted area {:.3f} m^2, waterplane {:.3f} m^2 at the "
        "design waterline\n",
        hull.dimensions().displaced_volume_m3, s.wetted_area_m2, s.waterplane_area_m2);
    if (hull.dimensions().displaced_volume_m3 == 0.104) {
      // Published wetted areas of singles are about 2.0-2.4 m^2.
      EXPECT_GT(s.wetted_area_m2, 1.5);
      EXPECT_LT(s.wetted_area_m2, 3.0);
    }
  }
}

TEST(HullHydrostatics, FailuresNameTheNumbers) {
  const HullHydrostatics hydrostatics{SemiEllipsoidHull()};
  // The whole semi-ellipsoid holds 2/3 pi a b c = 1.508 m^3.
  HydrostaticEquilibrium eq = hydrostatics.FindEquilibrium(2000.0, 0.0, kRho_kg_m3, kG_m_s2);
  EXPECT_EQ(eq.termination, HydrostaticEquilibrium::Termination::kCannotFloat);
  EXPECT_NE(eq.message.find("cannot float 2000 kg"), std::string::npos) << eq.message;
  eq = hydrostatics.FindEquilibrium(400.0, 3.5, kRho_kg_m3, kG_m_s2);
  EXPECT_EQ(eq.termination, HydrostaticEquilibrium::Termination::kCannotFloat);
  EXPECT_NE(eq.message.find("x_b = 3.5 m"), std::string::npos) << eq.message;
  eq = hydrostatics.FindEquilibrium(1400.0, 0.5, kRho_kg_m3, kG_m_s2);
  EXPECT_EQ(eq.termination, HydrostaticEquilibrium::Termination::kCannotFloat);
  EXPECT_NE(eq.message.find("under water at the bow"), std::string::npos) << eq.message;
  EXPECT_THROW(hydrostatics.FindEquilibrium(-1.0, 0.0, kRho_kg_m3, kG_m_s2), std::invalid_argument);

  HullHydrostatics::Options options;
  options.columns_along_x = 0;
  try {
    HullHydrostatics(SemiEllipsoidHull(), options);
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("columns_along_x = 0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rowflow
