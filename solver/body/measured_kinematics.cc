#include "solver/body/measured_kinematics.h"

#include <fmt/format.h>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string_view>

#include "solver/io/csv_reader.h"

namespace rowflow {
namespace {

constexpr int kNumSeries = 2 * kNumSegments;
constexpr int kMinSamples = 8;
constexpr int kScanPointsPerInterval = 8;  // extremum search before bisection
constexpr double kPhaseTolerance = 1e-12;  // bisection width, cycles
constexpr double kCatchTolerance = 0.05;   // of the hands' travel
constexpr int kHandsX = 2 * static_cast<int>(Segment::kHands);

// Required column j: 0 is the phase, 1 + series the positions.
std::string ColumnName(int j) {
  if (j == 0) return "phase";
  const int series = j - 1;
  return fmt::format("{}_{}_m", SegmentName(static_cast<Segment>(series / 2)),
                     series % 2 == 0 ? "x" : "z");
}

}  // namespace

MeasuredKinematics::MeasuredKinematics(const std::string& path) : source_(path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(fmt::format("{}: cannot read the kinematics file", path));
  std::vector<size_t> field_of_column;  // by required column, once the header is read
  std::vector<double> values_m;         // row-major, samples x kNumSeries
  std::string line;
  for (int line_number = 1; std::getline(in, line); ++line_number) {
    const std::string_view text = io::TrimCsvField(line);
    if (text.empty() || text.front() == '#') continue;
    const std::vector<std::string_view> fields = io::SplitCsvLine(text);
    const auto where = [&](int j) {
      return fmt::format("{}:{}: column {}", path, line_number, ColumnName(j));
    };
    if (field_of_column.empty()) {
      for (int j = 0; j <= kNumSeries; ++j) {
        const auto found = std::find(fields.begin(), fields.end(), ColumnName(j));
        if (found == fields.end())
          throw std::invalid_argument(where(j) + ": missing in the header");
        if (std::find(found + 1, fields.end(), ColumnName(j)) != fields.end())
          throw std::invalid_argument(where(j) + ": repeated in the header");
        field_of_column.push_back(found - fields.begin());
      }
      continue;
    }
    for (int j = 0; j <= kNumSeries; ++j) {
      if (field_of_column[j] >= fields.size()) throw std::invalid_argument(where(j) + ": no value");
      const std::string_view field = fields[field_of_column[j]];
      double value = 0;
      const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), value);
      if (error != std::errc() || end != field.data() + field.size() || !std::isfinite(value))
        throw std::invalid_argument(
            fmt::format("{}: \"{}\" is not a finite number", where(j), field));
      if (j > 0) {
        values_m.push_back(value);
      } else if (value < 0 || value >= 1) {
        throw std::invalid_argument(fmt::format("{}: {} is outside [0, 1)", where(j), value));
      } else if (!phase_.empty() && value <= phase_.back()) {
        throw std::invalid_argument(fmt::format("{}: {} does not increase from the previous {}",
                                                where(j), value, phase_.back()));
      } else {
        phase_.push_back(value);
      }
    }
  }
  if (field_of_column.empty()) throw std::invalid_argument(fmt::format("{}: no header row", path));
  const int n = num_samples();
  if (n < kMinSamples)
    throw std::invalid_argument(
        fmt::format("{}: {} data rows, at least {} needed", path, n, kMinSamples));
  value_m_ = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, kNumSeries, Eigen::RowMajor>>(
      values_m.data(), n, kNumSeries);

  // Periodic spline: continuity of the slope at every knot, the interval
  // after knot n - 1 closing the cycle on knot 0.
  const auto width = [&](int i) {
    return i == n - 1 ? phase_[0] + 1 - phase_[i] : phase_[i + 1] - phase_[i];
  };
  // The system is cyclic tridiagonal, symmetric and strictly diagonally
  // dominant (so positive definite): a sparse LDL^T solves it in O(n), where
  // a dense factorization took O(n^3) time and O(n^2) memory (32 s and 32 MB
  // for 2000 rows).
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(3 * static_cast<size_t>(n));
  Eigen::MatrixXd rhs(n, kNumSeries);
  for (int i = 0; i < n; ++i) {
    const int prev = (i + n - 1) % n, next = (i + 1) % n;
    const double h_prev = width(prev), h = width(i);
    entries.emplace_back(i, prev, h_prev);
    entries.emplace_back(i, i, 2 * (h_prev + h));
    entries.emplace_back(i, next, h);
    rhs.row(i) = 6 * ((value_m_.row(next) - value_m_.row(i)) / h -
                      (value_m_.row(i) - value_m_.row(prev)) / h_prev);
  }
  Eigen::SparseMatrix<double> system(n, n);
  system.setFromTriplets(entries.begin(), entries.end());  // duplicates (n = 2) summed
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(system);
  if (ldlt.info() != Eigen::Success)
    throw std::invalid_argument(fmt::format("{}: the phases give a singular spline system", path));
  curvature_m_ = ldlt.solve(rhs);

  finish_phase_ = Extremum(kHandsX, +1);
  const double catch_phase = Extremum(kHandsX, -1);
  const double min_m = Spline(kHandsX, catch_phase, 0);
  const double travel_m = Spline(kHandsX, finish_phase_, 0) - min_m;
  const double above_catch_m = Spline(kHandsX, 0.0, 0) - min_m;
  if (above_catch_m > kCatchTolerance * travel_m)
    throw std::invalid_argument(
        fmt::format("{}: phase 0 is not the catch: hands_x_m there is {:.3f} m above its minimum "
                    "at phase {:.4f}",
                    path, above_catch_m, catch_phase));
}

double MeasuredKinematics::Extremum(int series, double sign) const {
  // A local extremum is a sign change of the slope; the scan covers one
  // period from knot 0 and bisects every change from rising to falling.
  const int n = num_samples(), points = n * kScanPointsPerInterval;
  const auto slope = [&](double p) { return sign * Spline(series, p, 1); };
  const auto scan_phase = [&](int k) {
    const int i = k / kScanPointsPerInterval;
    const double start = i == n ? phase_[0] + 1 : phase_[i];
    const double end = i >= n - 1 ? phase_[0] + 1 : phase_[i + 1];
    return start + (end - start) * (k % kScanPointsPerInterval) / kScanPointsPerInterval;
  };
  double best_phase = NAN, best_value = -INFINITY;
  for (int k = 0; k < points; ++k) {
    double lo = scan_phase(k), hi = scan_phase(k + 1);
    if (!(slope(lo) > 0 && slope(hi) <= 0)) continue;
    while (hi - lo > kPhaseTolerance) {
      const double mid = 0.5 * (lo + hi);
      (slope(mid) > 0 ? lo : hi) = mid;
    }
    const double p = 0.5 * (lo + hi), value = sign * Spline(series, p, 0);
    if (value > best_value) best_phase = p - std::floor(p), best_value = value;
  }
  if (std::isnan(best_phase))
    throw std::invalid_argument(fmt::format("{}: column {} has no {} (constant over the cycle)",
                                            source_, ColumnName(1 + series),
                                            sign > 0 ? "maximum" : "minimum"));
  return best_phase;
}

}  // namespace rowflow
