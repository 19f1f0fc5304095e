#include "solver/hull/offset_table_hull.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace rowflow {
namespace {

namespace fs = std::filesystem;

// Constant elliptic section, half-breadth b and depth d, over [x0, x1].
constexpr double kB = 0.3, kD = 0.2, kX0 = -2.0, kX1 = 3.0;

OffsetTableHull ConstantSectionHull() {
  // A middle station with the same section: interpolation keeps it constant.
  return OffsetTableHull({{kX0, kB, kD}, {0.5, kB, kD}, {kX1, kB, kD}});
}

// A tapered hull: breadth and depth vary piecewise linearly.
OffsetTableHull TaperedHull() {
  return OffsetTableHull(
      {{0.0, 0.10, 0.10}, {2.0, 0.40, 0.30}, {5.0, 0.30, 0.25}, {6.0, 0.05, 0.05}});
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected std::invalid_argument";
  return "";
}

::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

TEST(OffsetTableHull, EllipticSectionDisplacesHalfAnEllipticCylinder) {
  const OffsetTableHull hull = ConstantSectionHull();
  // Exact: half an ellipse of semi-axes b, d, swept over x1 - x0.
  const double exact_m3 = 0.5 * M_PI * kB * kD * (kX1 - kX0);
  // The generic quadrature (HullShape::DisplacedVolume_m3) is a 2000 x 400
  // midpoint rule over the footprint box [x0, x1] x [-b, b]. Along x the
  // integrand is constant, so that direction is exact. Across, the section
  // d sqrt(1 - (y/b)^2) has square-root endpoints, where the midpoint rule
  // errs by O(h^1.5) (Navot): with h = 2 / 400 in y / b, the relative error is
  // 2 zeta(-1/2, 1/2) sqrt(2) h^1.5 / (pi / 2) = 3.9e-5 (an overestimate).
  // Tolerance: 1e-4 relative.
  const double v_m3 = hull.HullShape::DisplacedVolume_m3(0.0);
  EXPECT_NEAR(v_m3, exact_m3, 1e-4 * exact_m3);
  EXPECT_GT(v_m3, exact_m3);  // the predicted sign of the endpoint error
  EXPECT_NEAR(hull.DisplacedVolume_m3(0.0), v_m3, 1e-12 * exact_m3);
}

TEST(OffsetTableHull, VolumeBelowAFreeboardIsTheEllipticSegment) {
  const OffsetTableHull hull = ConstantSectionHull();
  // Deck plane at f = d / 2 above water: the section below the waterline is
  // b d (asin(a) - a s) with s = f / d, a = sqrt(1 - s^2), i.e.
  // b d (pi / 3 - sqrt(3) / 4). The integrand now has kinks, not square-root
  // endpoints, at the waterline: the midpoint error is O(h^2), 3e-6 relative.
  const double exact_m3 = kB * kD * (M_PI / 3 - std::sqrt(3.0) / 4) * (kX1 - kX0);
  EXPECT_NEAR(hull.DisplacedVolume_m3(0.5 * kD), exact_m3, 1e-4 * exact_m3);
  // Floating clear of the water: nothing displaced.
  EXPECT_EQ(hull.DisplacedVolume_m3(kD), 0.0);
  EXPECT_EQ(hull.DisplacedVolume_m3(1.0), 0.0);
}

TEST(OffsetTableHull, FootprintAndMaxDepth) {
  const OffsetTableHull hull = TaperedHull();
  EXPECT_EQ(hull.footprint_min_m().x(), 0.0);
  EXPECT_EQ(hull.footprint_max_m().x(), 6.0);
  EXPECT_EQ(hull.footprint_min_m().y(), -0.40);
  EXPECT_EQ(hull.footprint_max_m().y(), 0.40);
  EXPECT_EQ(hull.max_depth_m(), 0.30);
  EXPECT_EQ(hull.name(), "offset_table");
}

TEST(OffsetTableHull, DepthOfTheEllipticSections) {
  const OffsetTableHull c = ConstantSectionHull();
  EXPECT_DOUBLE_EQ(c.Depth(1.0, 0.0, nullptr), -kD);
  EXPECT_DOUBLE_EQ(c.Depth(-1.0, 0.5 * kB, nullptr), -kD * std::sqrt(0.75));
  EXPECT_DOUBLE_EQ(c.Depth(2.9, -0.6 * kB, nullptr), -kD * 0.8);
  // Tapered: linear interpolation of b and d between stations 2 and 5.
  const OffsetTableHull t = TaperedHull();
  const double w = (3.5 - 2.0) / 3.0;
  const double b = 0.40 + w * (0.30 - 0.40), d = 0.30 + w * (0.25 - 0.30);
  EXPECT_DOUBLE_EQ(t.Depth(3.5, 0.0, nullptr), -d);
  EXPECT_DOUBLE_EQ(t.Depth(3.5, 0.5 * b, nullptr), -d * std::sqrt(0.75));
  // At a station the section is the station's.
  EXPECT_DOUBLE_EQ(t.Depth(2.0, 0.0, nullptr), -0.30);
  EXPECT_DOUBLE_EQ(t.Depth(5.0, 0.0, nullptr), -0.25);
}

TEST(OffsetTableHull, DepthIsZeroOutsideTheFootprint) {
  const OffsetTableHull hull = TaperedHull();
  struct P {
    double x, y;
  };
  // Beyond the end stations, at them, beyond the local half-breadth (which
  // is inside the footprint box), and far away.
  const P outside[] = {{-0.1, 0.0}, {0.0, 0.0},  {6.0, 0.0},   {6.5, 0.0},  {3.0, 0.5},
                       {3.0, -0.5}, {1.0, 0.25}, {1.0, -0.25}, {5.9, 0.08}, {1e3, 1e3},
                       {2.0, 0.40}, {2.0, -0.40}};
  for (const P& p : outside) {
    SCOPED_TRACE(::testing::Message() << "x = " << p.x << ", y = " << p.y);
    Eigen::Vector2d g(7.0, 7.0);
    EXPECT_EQ(hull.Depth(p.x, p.y, &g), 0.0);
    EXPECT_EQ(g.x(), 0.0);
    EXPECT_EQ(g.y(), 0.0);
    EXPECT_EQ(hull.Depth(p.x, p.y, nullptr), 0.0);
  }
  // Inside, strictly below the deck plane.
  EXPECT_LT(hull.Depth(1.0, 0.2, nullptr), 0.0);
  EXPECT_LT(hull.Depth(5.9, 0.0, nullptr), 0.0);
}

TEST(OffsetTableHull, GradientMatchesCentralDifferencesInside) {
  const OffsetTableHull hull = TaperedHull();
  // Points away from the stations (kinks in x) and from the sides (where the
  // slope is unbounded), on both panels and both sides.
  const double xs[] = {0.7, 1.3, 2.6, 3.1, 4.4, 5.3, 5.8};
  const double fractions[] = {0.0, 0.3, -0.3, 0.6, -0.8};
  const double e = 1e-6;
  for (double x : xs) {
    for (double f : fractions) {
      // Local half-breadth from the depth profile: Depth(x, 0) = -d(x), and
      // b(x) from the table (linear between stations).
      const double b = [&] {
        const double sx[] = {0.0, 2.0, 5.0, 6.0}, sb[] = {0.10, 0.40, 0.30, 0.05};
        for (int k = 0; k < 3; ++k)
          if (x < sx[k + 1]) return sb[k] + (x - sx[k]) / (sx[k + 1] - sx[k]) * (sb[k + 1] - sb[k]);
        return 0.0;
      }();
      const double y = f * b;
      SCOPED_TRACE(::testing::Message() << "x = " << x << ", y = " << y);
      Eigen::Vector2d g;
      const double r = hull.Depth(x, y, &g);
      EXPECT_LT(r, 0.0);
      EXPECT_DOUBLE_EQ(hull.Depth(x, y, nullptr), r);
      const double dx =
          (hull.Depth(x + e, y, nullptr) - hull.Depth(x - e, y, nullptr)) / (2 * e);
      const double dy =
          (hull.Depth(x, y + e, nullptr) - hull.Depth(x, y - e, nullptr)) / (2 * e);
      // Truncation O(e^2 r''') ~ 1e-11 and round-off ~ 1e-16 / e = 1e-10.
      EXPECT_NEAR(g.x(), dx, 1e-7 * (1 + std::abs(dx)));
      EXPECT_NEAR(g.y(), dy, 1e-7 * (1 + std::abs(dy)));
    }
  }
  // On the centreline the cross slope vanishes; on a constant section the
  // longitudinal one does.
  Eigen::Vector2d g;
  hull.Depth(3.1, 0.0, &g);
  EXPECT_EQ(g.y(), 0.0);
  ConstantSectionHull().Depth(1.0, 0.1, &g);
  EXPECT_EQ(g.x(), 0.0);
  EXPECT_GT(g.y(), 0.0);  // the skin rises toward port
}

TEST(OffsetTableHull, InvalidStationsAreRejected) {
  EXPECT_EQ(ErrorOf([] { OffsetTableHull({{0.0, 0.1, 0.1}}, "t.csv"); }),
            "t.csv: an offset table needs at least 2 stations");
  EXPECT_EQ(ErrorOf([] { OffsetTableHull({{0.0, 0.1, 0.1}, {0.0, 0.1, 0.1}}, "t.csv"); }),
            "t.csv: station 1 has x_m = 0 not above the previous station's 0");
  EXPECT_EQ(ErrorOf([] { OffsetTableHull({{0.0, 0.1, 0.1}, {1.0, -0.1, 0.1}}, "t.csv"); }),
            "t.csv: station 1 has half_breadth_m = -0.1, depth_m = 0.1 (both must be >= 0)");
  EXPECT_EQ(ErrorOf([] { OffsetTableHull({{0.0, 0.0, 0.1}, {1.0, 0.0, 0.2}}, "t.csv"); }),
            "t.csv: every station has zero breadth or depth");
  const std::string n =
      ErrorOf([] { OffsetTableHull({{0.0, 0.1, 0.1}, {NAN, 0.1, 0.1}}, "t.csv"); });
  EXPECT_TRUE(Contains(n, "t.csv: station 1 has x_m = nan")) << n;
}

class OffsetTableCsv : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = (fs::path(::testing::TempDir()) / ("rowflow_offset_table_hull_test_" +
                                               std::to_string(::getpid()) + "_" + info->name() +
                                               ".csv"))
                .string();
  }
  void TearDown() override { fs::remove(path_); }
  void Write(const std::string& text) {
    std::ofstream f(path_);
    f << text;
  }
  std::string path_;
};

TEST_F(OffsetTableCsv, ReadsTheTableLikeTheStations) {
  // Spaces, CRLF line ends and blank lines are tolerated.
  Write("x_m, half_breadth_m, depth_m\r\n-2, 0.3, 0.2\r\n\r\n0.5,0.3,0.2\r\n3.0,0.3,0.2\r\n");
  const OffsetTableHull from_csv = OffsetTableHull::FromCsv(path_);
  const OffsetTableHull direct = ConstantSectionHull();
  for (double x : {-1.9, -0.3, 0.5, 1.7, 2.99})
    for (double y : {0.0, 0.1, -0.25})
      EXPECT_EQ(from_csv.Depth(x, y, nullptr), direct.Depth(x, y, nullptr)) << x << " " << y;
  EXPECT_EQ(from_csv.footprint_min_m(), direct.footprint_min_m());
  EXPECT_EQ(from_csv.footprint_max_m(), direct.footprint_max_m());
}

TEST_F(OffsetTableCsv, BadFilesNameFileAndLine) {
  Write("x_m;half_breadth_m;depth_m\n0;0.1;0.1\n");
  EXPECT_EQ(ErrorOf([&] { OffsetTableHull::FromCsv(path_); }),
            path_ + ":1: header must be 'x_m,half_breadth_m,depth_m', found "
                    "'x_m;half_breadth_m;depth_m'");
  Write("");
  EXPECT_EQ(ErrorOf([&] { OffsetTableHull::FromCsv(path_); }),
            path_ + ":1: header must be 'x_m,half_breadth_m,depth_m', found ''");
  Write("x_m,half_breadth_m,depth_m\n0,0.1,0.1\n1,,0.1\n");
  EXPECT_EQ(ErrorOf([&] { OffsetTableHull::FromCsv(path_); }),
            path_ + ":3: column 2 = '' is not a number");
  Write("x_m,half_breadth_m,depth_m\n0,0.1,0.1\n1,0.1,0.1\n2,0.1\n");
  EXPECT_EQ(ErrorOf([&] { OffsetTableHull::FromCsv(path_); }), path_ + ":4: expected 3 columns");
  Write("x_m,half_breadth_m,depth_m\n0,0.1,0.1\n");
  EXPECT_EQ(ErrorOf([&] { OffsetTableHull::FromCsv(path_); }),
            path_ + ": an offset table needs at least 2 stations");
  const std::string missing = path_ + ".missing";
  EXPECT_EQ(ErrorOf([&] { OffsetTableHull::FromCsv(missing); }),
            "cannot read offset table '" + missing + "'");
}

TEST_F(OffsetTableCsv, ExtraColumnsAreRejected) {
  // A row with a fourth column does not match the header
  // "x_m,half_breadth_m,depth_m" (e.g. a table with an extra column, or a
  // value with a decimal comma such as "0,5" shifting the columns).
  Write("x_m,half_breadth_m,depth_m\n0,0.1,0.1\n1,0.1,0.1,7\n");
  bool threw = false;
  try {
    OffsetTableHull::FromCsv(path_);
  } catch (const std::invalid_argument& e) {
    threw = true;
    EXPECT_TRUE(Contains(e.what(), path_ + ":3:")) << e.what();
  }
  EXPECT_TRUE(threw) << "columns after the third must be rejected";
}

}  // namespace
}  // namespace rowflow
