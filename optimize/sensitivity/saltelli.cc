#include "optimize/sensitivity/saltelli.h"
#include "optimize/sensitivity/portable_random.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <tuple>
#include <utility>

namespace rowflow::sensitivity {
namespace {

// The bootstrap's generator is seeded with seed ^ this, so that it does not
// replay the stream that drew the design.
constexpr uint64_t kBootstrapSeedMix = 0x5A17E11B00757A9EULL;


// The estimators' input: the values of the M rows used, A, B and A_B^i,
// rows in design order.
struct RowValues {
  int M = 0, k = 0;
  std::vector<double> a, b;
  std::vector<std::vector<double>> ab;  // k vectors of M
};

// Mean, variance and the k first-order and total indices over the rows
// `rows` (indices into RowValues, repeats allowed: a bootstrap resample).
struct Estimates {
  double mean = SobolIndex::kNaN, variance = SobolIndex::kNaN;
  std::vector<double> first, total;
};

Estimates Estimate(const RowValues& v, const std::vector<int>& rows) {
  Estimates e;
  const double nan = SobolIndex::kNaN;
  e.first.assign(v.k, nan);
  e.total.assign(v.k, nan);
  const int M = static_cast<int>(rows.size());
  if (M == 0) return e;
  double sum = 0.0;
  for (int j : rows) sum += v.a[j] + v.b[j];
  e.mean = sum / (2.0 * M);
  if (M < 2) return e;
  double squares = 0.0;
  for (int j : rows) {
    const double da = v.a[j] - e.mean, db = v.b[j] - e.mean;
    squares += da * da + db * db;
  }
  e.variance = squares / (2.0 * M - 1.0);
  if (!(e.variance > 0.0)) return e;
  for (int i = 0; i < v.k; ++i) {
    const std::vector<double>& ab = v.ab[i];
    double first_sum = 0.0, total_sum = 0.0;
    for (int j : rows) {
      // f(A_B^i) - f(A) is unchanged by the centring; f(B) is centred.
      const double change = ab[j] - v.a[j];
      first_sum += (v.b[j] - e.mean) * change;
      total_sum += change * change;
    }
    e.first[i] = first_sum / M / e.variance;
    e.total[i] = total_sum / (2.0 * M) / e.variance;
  }
  return e;
}

// The q-quantile (q in [0, 1]) of sorted values, linear between order
// statistics (Hyndman & Fan type 7). NaN for no values.
double Quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return SobolIndex::kNaN;
  const double h = q * (static_cast<double>(sorted.size()) - 1.0);
  const size_t lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

// The percentile interval of the finite values among `samples`.
std::pair<double, double> PercentileInterval(std::vector<double> samples, double confidence) {
  std::erase_if(samples, [](double s) { return !std::isfinite(s); });
  std::sort(samples.begin(), samples.end());
  return {Quantile(samples, 0.5 * (1.0 - confidence)), Quantile(samples, 0.5 * (1.0 + confidence))};
}

}  // namespace

bool SaltelliOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (base_samples < 8) return fail(fmt::format("base_samples = {}: allowed >= 8", base_samples));
  if (bootstrap_resamples < 0)
    return fail(fmt::format("bootstrap_resamples = {}: allowed >= 0 (0: no intervals)", bootstrap_resamples));
  if (!(confidence > 0.0 && confidence < 1.0))
    return fail(fmt::format("confidence = {}: allowed (0, 1)", confidence));
  return true;
}

SaltelliDesign SaltelliDesign::Create(int k, const SaltelliOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("SaltelliOptions: " + error);
  if (k < 1) throw std::invalid_argument(fmt::format("SaltelliDesign: k = {}: allowed >= 1", k));
  const int64_t points = static_cast<int64_t>(options.base_samples) * (static_cast<int64_t>(k) + 2);
  if (points > std::numeric_limits<int>::max())
    throw std::invalid_argument(fmt::format(
        "SaltelliDesign: base_samples = {} with k = {} asks for {} points: allowed <= {}",
        options.base_samples, k, points, std::numeric_limits<int>::max()));
  SaltelliDesign d;
  d.k = k;
  d.N = options.base_samples;
  d.A.resize(d.N, k);
  d.B.resize(d.N, k);
  std::mt19937_64 gen(options.seed);
  for (Eigen::MatrixXd* m : {&d.A, &d.B})
    for (int c = 0; c < k; ++c)
      for (int r = 0; r < d.N; ++r) (*m)(r, c) = UnitDraw(gen);
  return d;
}

Eigen::MatrixXd SaltelliDesign::AB(int i) const {
  Eigen::MatrixXd m = A;
  m.col(i) = B.col(i);
  return m;
}

Eigen::MatrixXd SaltelliDesign::Points() const {
  Eigen::MatrixXd p(num_points(), k);
  p.topRows(N) = A;
  p.middleRows(N, N) = B;
  for (int i = 0; i < k; ++i) p.middleRows(RowAB(i, 0), N) = AB(i);
  return p;
}

SobolResult EstimateSobol(const SaltelliDesign& design, const Eigen::VectorXd& f,
                          const SaltelliOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("SaltelliOptions: " + error);
  if (f.size() != design.num_points())
    throw std::invalid_argument(fmt::format(
        "EstimateSobol: {} values for a design of {} points (N = {}, k = {}: N (k + 2))", f.size(),
        design.num_points(), design.N, design.k));
  const int k = design.k, N = design.N;

  // 1. The rows whose k + 2 values are all finite.
  RowValues v;
  v.k = k;
  v.ab.resize(k);
  for (int j = 0; j < N; ++j) {
    bool ok = std::isfinite(f[design.RowA(j)]) && std::isfinite(f[design.RowB(j)]);
    for (int i = 0; i < k && ok; ++i) ok = std::isfinite(f[design.RowAB(i, j)]);
    if (!ok) continue;
    v.a.push_back(f[design.RowA(j)]);
    v.b.push_back(f[design.RowB(j)]);
    for (int i = 0; i < k; ++i) v.ab[i].push_back(f[design.RowAB(i, j)]);
  }
  v.M = static_cast<int>(v.a.size());

  SobolResult result;
  result.evaluations = design.num_points();
  result.failed = N - v.M;
  result.indices.assign(k, SobolIndex{});

  // 2. The point estimates over all M rows.
  std::vector<int> rows(v.M);
  for (int j = 0; j < v.M; ++j) rows[j] = j;
  const Estimates point = Estimate(v, rows);
  result.mean = point.mean;
  result.variance = point.variance;
  for (int i = 0; i < k; ++i) {
    result.indices[i].first = point.first[i];
    result.indices[i].total = point.total[i];
  }
  if (!(point.variance > 0.0) || options.bootstrap_resamples == 0) return result;

  // 3. Bootstrap over the rows: resample b draws its M rows in order.
  const int R = options.bootstrap_resamples;
  std::vector<std::vector<double>> first(k, std::vector<double>(R)), total(k, std::vector<double>(R));
  std::mt19937_64 gen(options.seed ^ kBootstrapSeedMix);
  for (int b = 0; b < R; ++b) {
    for (int j = 0; j < v.M; ++j) rows[j] = static_cast<int>(IndexDraw(gen, static_cast<uint64_t>(v.M)));
    const Estimates e = Estimate(v, rows);
    for (int i = 0; i < k; ++i) {
      first[i][b] = e.first[i];
      total[i][b] = e.total[i];
    }
  }
  for (int i = 0; i < k; ++i) {
    std::tie(result.indices[i].first_low, result.indices[i].first_high) =
        PercentileInterval(std::move(first[i]), options.confidence);
    std::tie(result.indices[i].total_low, result.indices[i].total_high) =
        PercentileInterval(std::move(total[i]), options.confidence);
  }
  return result;
}

}  // namespace rowflow::sensitivity
