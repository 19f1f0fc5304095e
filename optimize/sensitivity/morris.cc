#include "optimize/sensitivity/morris.h"
#include "optimize/sensitivity/portable_random.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

namespace rowflow::sensitivity {

bool MorrisOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (trajectories < 2) return fail(fmt::format("trajectories = {}: allowed >= 2", trajectories));
  if (levels < 2 || levels % 2 != 0)
    return fail(fmt::format("levels = {}: allowed even and >= 2", levels));
  return true;
}

MorrisDesign MorrisDesign::Create(int k, const MorrisOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("MorrisOptions: " + error);
  if (k < 1) throw std::invalid_argument(fmt::format("MorrisDesign: k = {}: allowed >= 1", k));
  const int64_t points = static_cast<int64_t>(options.trajectories) * (static_cast<int64_t>(k) + 1);
  if (points > std::numeric_limits<int>::max())
    throw std::invalid_argument(fmt::format(
        "MorrisDesign: trajectories = {} with k = {} asks for {} points: allowed <= {}",
        options.trajectories, k, points, std::numeric_limits<int>::max()));
  MorrisDesign d;
  d.k = k;
  d.trajectories = options.trajectories;
  d.levels = options.levels;
  const int p = options.levels, half = p / 2;  // Delta = half grid steps
  d.delta = static_cast<double>(p) / (2.0 * (p - 1));
  d.grid_levels.resize(d.num_points(), k);
  d.step_parameter.resize(static_cast<size_t>(d.trajectories) * k);
  d.step_delta.resize(d.step_parameter.size());

  std::mt19937_64 gen(options.seed);
  std::vector<int> base(k), sign(k), order(k);
  for (int t = 0; t < d.trajectories; ++t) {
    for (int i = 0; i < k; ++i) base[i] = static_cast<int>(IndexDraw(gen, static_cast<uint64_t>(half)));
    for (int i = 0; i < k; ++i) sign[i] = IndexDraw(gen, 2) == 0 ? 1 : -1;
    std::iota(order.begin(), order.end(), 0);
    for (int i = k - 1; i > 0; --i)
      std::swap(order[i], order[IndexDraw(gen, static_cast<uint64_t>(i) + 1)]);
    // Point 0: x* where the coordinate will step up, x* + Delta where down.
    for (int i = 0; i < k; ++i) d.grid_levels(d.PointRow(t, 0), i) = base[i] + (sign[i] > 0 ? 0 : half);
    for (int s = 0; s < k; ++s) {
      const int i = order[s];
      d.grid_levels.row(d.PointRow(t, s + 1)) = d.grid_levels.row(d.PointRow(t, s));
      d.grid_levels(d.PointRow(t, s + 1), i) += sign[i] * half;
      d.step_parameter[d.StepIndex(t, s)] = i;
      d.step_delta[d.StepIndex(t, s)] = sign[i] * d.delta;
    }
  }
  return d;
}

Eigen::MatrixXd MorrisDesign::Points() const {
  return grid_levels.cast<double>() / static_cast<double>(levels - 1);
}

std::vector<MorrisEffect> EstimateMorris(const MorrisDesign& design, const Eigen::VectorXd& f) {
  if (f.size() != design.num_points())
    throw std::invalid_argument(fmt::format(
        "EstimateMorris: {} values for a design of {} points (r = {}, k = {}: r (k + 1))", f.size(),
        design.num_points(), design.trajectories, design.k));
  const int k = design.k;
  std::vector<std::vector<double>> effects(k);
  for (int t = 0; t < design.trajectories; ++t)
    for (int s = 0; s < k; ++s) {
      const double before = f[design.PointRow(t, s)], after = f[design.PointRow(t, s + 1)];
      if (!std::isfinite(before) || !std::isfinite(after)) continue;
      const int step = design.StepIndex(t, s);
      effects[design.step_parameter[step]].push_back((after - before) / design.step_delta[step]);
    }
  std::vector<MorrisEffect> result(k);
  for (int i = 0; i < k; ++i) {
    const std::vector<double>& ee = effects[i];
    MorrisEffect& m = result[i];
    m.effects = static_cast<int>(ee.size());
    if (ee.empty()) continue;
    double sum = 0.0, abs_sum = 0.0;
    for (double e : ee) {
      sum += e;
      abs_sum += std::abs(e);
    }
    m.mu = sum / m.effects;
    m.mu_star = abs_sum / m.effects;
    if (m.effects < 2) continue;
    double squares = 0.0;
    for (double e : ee) squares += (e - m.mu) * (e - m.mu);
    m.sigma = std::sqrt(squares / (m.effects - 1));
  }
  return result;
}

std::vector<int> MorrisSurvivors(const std::vector<std::vector<MorrisEffect>>& per_output,
                                 double relative_threshold, int max_survivors) {
  if (!(relative_threshold >= 0.0 && relative_threshold <= 1.0))
    throw std::invalid_argument(
        fmt::format("MorrisSurvivors: relative_threshold = {}: allowed [0, 1]", relative_threshold));
  if (max_survivors < 1)
    throw std::invalid_argument(fmt::format("MorrisSurvivors: max_survivors = {}: allowed >= 1", max_survivors));
  if (per_output.empty()) return {};
  const size_t k = per_output.front().size();
  for (size_t o = 0; o < per_output.size(); ++o)
    if (per_output[o].size() != k)
      throw std::invalid_argument(fmt::format(
          "MorrisSurvivors: output {} has {} parameters, output 0 has {}", o, per_output[o].size(), k));

  // The best ratio mu*_io / max mu*_o over the outputs, per parameter; 0
  // for none (no output, or no finite mu*).
  std::vector<double> ratio(k, 0.0);
  for (const std::vector<MorrisEffect>& effects : per_output) {
    double largest = 0.0;
    for (const MorrisEffect& e : effects)
      if (std::isfinite(e.mu_star)) largest = std::max(largest, e.mu_star);
    if (!(largest > 0.0)) continue;
    for (size_t i = 0; i < k; ++i)
      if (std::isfinite(effects[i].mu_star)) ratio[i] = std::max(ratio[i], effects[i].mu_star / largest);
  }
  std::vector<int> survivors;
  for (size_t i = 0; i < k; ++i)
    if (ratio[i] > 0.0 && ratio[i] >= relative_threshold) survivors.push_back(static_cast<int>(i));
  if (static_cast<int>(survivors.size()) > max_survivors) {
    std::stable_sort(survivors.begin(), survivors.end(), [&](int a, int b) { return ratio[a] > ratio[b]; });
    survivors.resize(max_survivors);
    std::sort(survivors.begin(), survivors.end());
  }
  return survivors;
}

}  // namespace rowflow::sensitivity
