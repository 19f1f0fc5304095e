#include "solver/hull/racing_shell_hull.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>

namespace rowflow {
namespace {

// Root of a continuous f with f(lo) < 0 <= f(hi) (or the reverse), by bisection.
double Bisect(const std::function<double(double)>& f, double lo, double hi) {
  const bool rising = f(hi) >= 0.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    ((f(mid) >= 0.0) == rising ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

// Design-waterline dimensions measured from Depth() alone, at the given
// freeboard of the deck plane.
struct Measured {
  double waterline_length_m, waterline_beam_m, draft_m;
};

Measured MeasureWaterline(const HullShape& hull, double freeboard_m) {
  const Eigen::Vector2d lo = hull.footprint_min_m(), hi = hull.footprint_max_m();
  const auto wet = [&](double x, double y) { return -freeboard_m - hull.Depth(x, y, nullptr); };
  // Keel-line crossings of the waterline, toward the bow and the stern.
  const double bow_m = Bisect([&](double x) { return -wet(x, 0.0); }, 0.0, hi.x());
  const double stern_m = Bisect([&](double x) { return wet(x, 0.0); }, lo.x(), 0.0);
  // Largest waterline breadth and keel depth over a scan of stations.
  double beam_m = 0.0, deepest_m = 0.0;
  const int stations = 2000;
  for (int i = 0; i <= stations; ++i) {
    const double x = stern_m + (bow_m - stern_m) * i / stations;
    deepest_m = std::max(deepest_m, -hull.Depth(x, 0.0, nullptr));
    if (wet(x, 0.0) <= 0.0) continue;
    const double port_m = Bisect([&](double y) { return -wet(x, y); }, 0.0, hi.y());
    const double starboard_m = Bisect([&](double y) { return wet(x, y); }, lo.y(), 0.0);
    beam_m = std::max(beam_m, port_m - starboard_m);
  }
  return {bow_m - stern_m, beam_m, deepest_m - freeboard_m};
}

// Brute-force midpoint rule for the volume of max(0, -freeboard - r_hat)
// over the footprint (points with r_hat < 0).
double BruteForceVolume_m3(const HullShape& hull, double freeboard_m, int nx, int ny) {
  const Eigen::Vector2d lo = hull.footprint_min_m(), hi = hull.footprint_max_m();
  const double dx = (hi.x() - lo.x()) / nx, dy = (hi.y() - lo.y()) / ny;
  double sum = 0.0;
  for (int i = 0; i < nx; ++i)
    for (int k = 0; k < ny; ++k) {
      const double r = hull.Depth(lo.x() + (i + 0.5) * dx, lo.y() + (k + 0.5) * dy, nullptr);
      if (r < 0.0) sum += std::max(0.0, -freeboard_m - r);
    }
  return sum * dx * dy;
}

void ExpectReproduces(const RacingShellHull& hull, const RacingShellDimensions& expected) {
  const RacingShellParameters& p = hull.parameters();
  fmt::print(
      "V {} m^3: deck length {:.4f} m, deck half-breadth {:.4f} m, keel depth {:.4f} m, "
      "fullness exponent {:.4f}\n",
      expected.displaced_volume_m3, p.deck_length_m, p.deck_half_breadth_m, p.keel_depth_m,
      p.fullness_exponent);
  SCOPED_TRACE(::testing::Message()
               << "V " << expected.displaced_volume_m3 << " L " << expected.waterline_length_m);
  const double f = hull.design_freeboard_m();
  EXPECT_DOUBLE_EQ(f, expected.freeboard_per_draft * expected.draft_m);
  const Measured m = MeasureWaterline(hull, f);
  EXPECT_NEAR(m.waterline_length_m, expected.waterline_length_m,
              1e-9 * expected.waterline_length_m);
  EXPECT_NEAR(m.waterline_beam_m, expected.waterline_beam_m, 1e-9 * expected.waterline_beam_m);
  EXPECT_NEAR(m.draft_m, expected.draft_m, 1e-12);
  const double volume_m3 = hull.DisplacedVolume_m3(f);
  EXPECT_NEAR(volume_m3, expected.displaced_volume_m3, 1e-6 * expected.displaced_volume_m3);
  // Independent check; the midpoint rule's O(h^2) error here is ~8e-7.
  EXPECT_NEAR(BruteForceVolume_m3(hull, f, 4000, 400), volume_m3, 5e-6 * volume_m3);
}

TEST(RacingShellHull, FitReproducesThePresetsDimensions) {
  ExpectReproduces(RacingShellHull::EmpacherSingle(), {0.104, 7.93, 0.274, 0.101});
  ExpectReproduces(RacingShellHull::Eight(), {0.862, 17.22, 0.554, 0.193});
  // The quad's interpolated dimensions (racing_shell_hull.cc).
  const RacingShellHull quad = RacingShellHull::Quad();
  const RacingShellDimensions& q = quad.dimensions();
  EXPECT_DOUBLE_EQ(q.displaced_volume_m3, 0.423);
  EXPECT_NEAR(q.waterline_length_m, 13.26, 0.005);
  EXPECT_NEAR(q.waterline_beam_m, 0.437, 0.0005);
  EXPECT_NEAR(q.draft_m, 0.155, 0.0005);
  ExpectReproduces(quad, q);
  EXPECT_EQ(quad.name(), "racing_shell");
}

TEST(RacingShellHull, FitHonoursAChosenFreeboard) {
  RacingShellDimensions d{0.104, 7.93, 0.274, 0.101, 0.5};
  const RacingShellHull hull = RacingShellHull::Fit(d);
  EXPECT_NEAR(hull.max_depth_m(), 1.5 * 0.101, 1e-15);
  ExpectReproduces(hull, d);
}

TEST(RacingShellHull, VolumeAtOtherFreeboardsMatchesBruteForce) {
  const RacingShellHull hull = RacingShellHull::Eight();
  const double keel_m = hull.max_depth_m();
  // Shallow, deep, deck at the water, deck awash by 2 cm.
  for (const double f : {0.8 * keel_m, 0.3 * keel_m, 0.0, -0.02}) {
    const double v = hull.DisplacedVolume_m3(f);
    // With the deck at the water the brute force sees the square-root edge
    // of the footprint and converges more slowly (1e-5 here).
    EXPECT_NEAR(BruteForceVolume_m3(hull, f, 4000, 400), v, 2e-5 * v) << "freeboard " << f;
  }
  EXPECT_EQ(hull.DisplacedVolume_m3(keel_m), 0.0);
  EXPECT_EQ(hull.DisplacedVolume_m3(keel_m + 0.1), 0.0);
}

TEST(RacingShellHull, GradientMatchesCentralDifferences) {
  for (const RacingShellHull& hull :
       {RacingShellHull::EmpacherSingle(), RacingShellHull::Eight(), RacingShellHull::Quad()}) {
    const double half_length_m = 0.5 * hull.parameters().deck_length_m;
    const double b0_m = hull.parameters().deck_half_breadth_m;
    for (const double s : {-0.9, -0.55, -0.1, 0.02, 0.3, 0.7, 0.95}) {
      for (const double eta : {-0.8, -0.3, 0.0, 0.45, 0.9}) {
        const double x = s * half_length_m;
        const double b_m =
            b0_m * std::sqrt(1.0 - std::pow(std::abs(s), hull.parameters().fullness_exponent));
        const double y = eta * b_m;
        Eigen::Vector2d g;
        hull.Depth(x, y, &g);
        const double e = 1e-6;
        const double dx = (hull.Depth(x + e, y, nullptr) - hull.Depth(x - e, y, nullptr)) / (2 * e);
        const double dy = (hull.Depth(x, y + e, nullptr) - hull.Depth(x, y - e, nullptr)) / (2 * e);
        EXPECT_NEAR(g.x(), dx, 1e-6 * (1.0 + std::abs(dx))) << "x " << x << " y " << y;
        EXPECT_NEAR(g.y(), dy, 1e-6 * (1.0 + std::abs(dy))) << "x " << x << " y " << y;
      }
    }
  }
}

TEST(RacingShellHull, OutsideTheFootprintIsTheDeckPlane) {
  const RacingShellHull hull = RacingShellHull::EmpacherSingle();
  const Eigen::Vector2d hi = hull.footprint_max_m();
  Eigen::Vector2d g(1.0, 1.0);
  EXPECT_EQ(hull.Depth(hi.x() + 0.01, 0.0, &g), 0.0);
  EXPECT_EQ(g.norm(), 0.0);
  EXPECT_EQ(hull.Depth(0.0, hi.y() + 0.01, &g), 0.0);
  EXPECT_NEAR(hull.Depth(0.0, 0.0, nullptr), -hull.max_depth_m(), 1e-15);
}

std::string FitError(const RacingShellDimensions& d) {
  try {
    RacingShellHull::Fit(d);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected std::invalid_argument";
  return "";
}

TEST(RacingShellHull, InvalidDimensionsThrowNamingTheDimension) {
  EXPECT_NE(FitError({-0.1, 7.93, 0.274, 0.101}).find("displaced_volume_m3 = -0.1"),
            std::string::npos);
  EXPECT_NE(FitError({0.104, 0.0, 0.274, 0.101}).find("waterline_length_m = 0"), std::string::npos);
  EXPECT_NE(FitError({0.104, 7.93, NAN, 0.101}).find("waterline_beam_m = nan"), std::string::npos);
  EXPECT_NE(FitError({0.104, 7.93, 0.274, -0.1}).find("draft_m = -0.1"), std::string::npos);
  EXPECT_NE(FitError({0.104, 7.93, 0.274, 0.101, 0.0}).find("freeboard_per_draft = 0"),
            std::string::npos);
  // More than the box L B T allows, and too little for p >= 1.
  for (const double v : {0.25, 0.01}) {
    const std::string error = FitError({v, 7.93, 0.274, 0.101});
    EXPECT_NE(error.find(fmt::format("displaced_volume_m3 = {}", v)), std::string::npos) << error;
    EXPECT_NE(error.find("feasible range"), std::string::npos) << error;
  }
}

}  // namespace
}  // namespace rowflow
