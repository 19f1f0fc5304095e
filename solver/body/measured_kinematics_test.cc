#include "solver/body/measured_kinematics.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

namespace rowflow {
namespace {

using ::testing::HasSubstr;

constexpr double kTwoPi = 2 * M_PI;
constexpr int kLeadingLines = 2;  // comment and blank line before the header
constexpr int kHandsX = 2 * static_cast<int>(Segment::kHands);

// Position series (2s: x_b of segment s, 2s + 1: z_b), metres, at a phase.
using Positions = std::function<double(int series, double phase)>;
// Header and rows of fields, as written.
using Table = std::vector<std::vector<std::string>>;

double Smooth(int series, double p) {
  if (series == kHandsX) return -std::cos(kTwoPi * p);
  return 0.1 * series + (0.2 + 0.01 * series) * std::sin(kTwoPi * p) +
         0.05 * std::cos(2 * kTwoPi * p);
}

// Non-uniform knots u + 0.5 sin(2 pi u) / (2 pi) for u = i / n, 0 at the catch.
double Knot(int i, int n) {
  const double u = static_cast<double>(i) / n;
  return u + 0.5 * std::sin(kTwoPi * u) / kTwoPi;
}

std::string Column(int series) {
  return fmt::format("{}_{}_m", SegmentName(static_cast<Segment>(series / 2)),
                     series % 2 == 0 ? "x" : "z");
}

// An extra column first, the positions in reverse order, the phase last.
Table MakeTable(int n, const Positions& f) {
  Table table(1, {"frame"});
  for (int series = 2 * kNumSegments - 1; series >= 0; --series) table[0].push_back(Column(series));
  table[0].push_back("phase");
  for (int i = 0; i < n; ++i) {
    const double p = Knot(i, n);
    std::vector<std::string> row = {fmt::format("{}", 100 + i)};
    for (int series = 2 * kNumSegments - 1; series >= 0; --series)
      row.push_back(fmt::format("{}", f(series, p)));
    row.push_back(fmt::format("{}", p));
    table.push_back(row);
  }
  return table;
}

int Field(const Table& table, const std::string& column) {
  return static_cast<int>(std::find(table[0].begin(), table[0].end(), column) - table[0].begin());
}

std::string Write(const std::string& name, const Table& table) {
  const auto path =
      std::filesystem::temp_directory_path() / ("rowflow_kinematics_" + name + ".csv");
  std::ofstream out(path);
  out << "# video-derived test data\n\n";
  for (const auto& row : table) out << fmt::format("{}\n", fmt::join(row, ", "));
  return path.string();
}

// The largest error of the spline at the mid-points between the n samples.
double MidpointError(int n) {
  const MeasuredKinematics k(Write(fmt::format("smooth{}", n), MakeTable(n, Smooth)));
  double error_m = 0;
  for (int i = 0; i < n; ++i) {
    const double mid = 0.5 * (Knot(i, n) + Knot(i + 1, n));
    const auto segments_m = k.SegmentsAt(mid);
    for (int series = 0; series < 2 * kNumSegments; ++series)
      error_m =
          std::max(error_m, std::abs(segments_m[series / 2][series % 2] - Smooth(series, mid)));
  }
  return error_m;
}

TEST(MeasuredKinematics, FourthOrderAtMidpoints) {
  const double e16 = MidpointError(16), e32 = MidpointError(32), e64 = MidpointError(64);
  const double order_32 = std::log2(e16 / e32), order_64 = std::log2(e32 / e64);
  fmt::print("midpoint errors {:.3e} {:.3e} {:.3e} m, orders {:.3f} {:.3f}\n", e16, e32, e64,
             order_32, order_64);
  EXPECT_GT(order_32, 3.5);
  EXPECT_GT(order_64, 3.5);
  EXPECT_LT(e64, 1e-5);
}

TEST(MeasuredKinematics, ExactAtKnotsAndPeriodic) {
  const int n = 24;
  const MeasuredKinematics k(Write("knots", MakeTable(n, Smooth)));
  EXPECT_EQ(k.num_samples(), n);
  EXPECT_THAT(k.source(), HasSubstr("rowflow_kinematics_knots"));
  for (int i = 0; i < n; ++i) {
    const double p = Knot(i, n);
    const auto at_knot = k.SegmentsAt(p), next_cycle = k.SegmentsAt(p + 3),
               before = k.SegmentsAt(p - 2);
    for (int series = 0; series < 2 * kNumSegments; ++series) {
      EXPECT_NEAR(at_knot[series / 2][series % 2], Smooth(series, p), 1e-12);
      EXPECT_NEAR(next_cycle[series / 2][series % 2], Smooth(series, p), 1e-12);
      EXPECT_NEAR(before[series / 2][series % 2], Smooth(series, p), 1e-12);
    }
  }
}

TEST(MeasuredKinematics, ValueAndSlopeContinuousAcrossTheWrap) {
  const MeasuredKinematics k(Write("wrap", MakeTable(16, Smooth)));
  const double eta = 1e-6, delta = 1e-7;
  const auto slope = [&](double p, int s, int axis) {
    return (k.SegmentsAt(p + delta)[s][axis] - k.SegmentsAt(p - delta)[s][axis]) / (2 * delta);
  };
  const auto below = k.SegmentsAt(1 - 1e-12), above = k.SegmentsAt(0.0);
  for (int s = 0; s < kNumSegments; ++s)
    for (int axis = 0; axis < 2; ++axis) {
      EXPECT_NEAR(below[s][axis], above[s][axis], 1e-10);
      EXPECT_NEAR(slope(1 - eta, s, axis), slope(eta, s, axis), 1e-4);
    }
}

TEST(MeasuredKinematics, FinishAtTheLargestHandsX) {
  const auto hands = [](double p) {
    return -std::cos(kTwoPi * p) + 0.15 * std::sin(2 * kTwoPi * p);
  };
  const auto f = [&](int series, double p) {
    return series == kHandsX ? hands(p) : Smooth(series, p);
  };
  // The true finish: the slope 2 pi sin(2 pi p) + 0.6 pi cos(4 pi p) changes sign in [0.5, 0.75].
  double lo = 0.5, hi = 0.75;
  while (hi - lo > 1e-14) {
    const double mid = 0.5 * (lo + hi);
    (kTwoPi * std::sin(kTwoPi * mid) + 0.6 * M_PI * std::cos(2 * kTwoPi * mid) > 0 ? lo : hi) = mid;
  }
  const MeasuredKinematics k(Write("finish", MakeTable(200, f)));
  fmt::print("finish phase {:.10f}, exact {:.10f}\n", k.finish_phase(), lo);
  EXPECT_NEAR(k.finish_phase(), lo, 1e-6);
  EXPECT_GT(k.SegmentsAt(k.finish_phase())[static_cast<int>(Segment::kHands)].x(), hands(0.5));
}

// The constructor's message for a table, or "" when it accepts the table.
std::string ErrorOf(const std::string& name, const Table& table) {
  try {
    MeasuredKinematics k(Write(name, table));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(MeasuredKinematics, MissingColumnNamesIt) {
  Table table = MakeTable(16, Smooth);
  table[0][Field(table, "forearms_z_m")] = "forearms_y_m";
  EXPECT_THAT(ErrorOf("missing", table), HasSubstr("column forearms_z_m: missing"));
}

TEST(MeasuredKinematics, NonIncreasingPhaseNamesTheLine) {
  Table table = MakeTable(16, Smooth);
  table[5][Field(table, "phase")] = table[4][Field(table, "phase")];
  EXPECT_THAT(ErrorOf("monotone", table),
              HasSubstr(fmt::format(":{}: column phase", 5 + 1 + kLeadingLines)));
  table[5][Field(table, "phase")] = "1";
  EXPECT_THAT(ErrorOf("range", table), HasSubstr("outside [0, 1)"));
}

TEST(MeasuredKinematics, TooFewRows) {
  EXPECT_THAT(ErrorOf("few", MakeTable(7, Smooth)), HasSubstr("7 data rows, at least 8"));
}

TEST(MeasuredKinematics, NonNumericValueNamesLineAndColumn) {
  Table table = MakeTable(16, Smooth);
  table[3][Field(table, "shanks_x_m")] = "0.3x";
  const std::string error = ErrorOf("numeric", table);
  EXPECT_THAT(error, HasSubstr(fmt::format(":{}: column shanks_x_m", 3 + 1 + kLeadingLines)));
  EXPECT_THAT(error, HasSubstr("\"0.3x\" is not a finite number"));
  table[3][Field(table, "shanks_x_m")] = "inf";
  EXPECT_THAT(ErrorOf("finite", table), HasSubstr("\"inf\" is not a finite number"));
}

TEST(MeasuredKinematics, MissingFileNamesThePath) {
  const std::string path = "/nonexistent/rowflow/kinematics.csv";
  try {
    MeasuredKinematics k(path);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
  }
}

TEST(MeasuredKinematics, FileMustStartAtTheCatch) {
  const auto f = [](int series, double p) {
    return series == kHandsX ? -std::cos(kTwoPi * (p - 0.1)) : Smooth(series, p);
  };
  const std::string error = ErrorOf("late", MakeTable(64, f));
  EXPECT_THAT(error, HasSubstr("rowflow_kinematics_late.csv"));
  EXPECT_THAT(error, HasSubstr("not the catch"));
  EXPECT_THAT(error, HasSubstr("phase 0.1000"));
}

TEST(MeasuredKinematics, ConstantHandsHaveNoFinish) {
  const auto f = [](int series, double p) { return series == kHandsX ? 0.4 : Smooth(series, p); };
  EXPECT_THAT(ErrorOf("constant", MakeTable(16, f)), HasSubstr("hands_x_m has no maximum"));
}

}  // namespace
}  // namespace rowflow
