#include "solver/model/wake_angle.h"

#include <fmt/format.h>

#include <cmath>

namespace rowflow {

WakeAngleResult MeasureWakeAngle(const Mesh& mesh, const CellFieldSampler& sampler,
                                 const Eigen::VectorXd& eta_cell, double x_bow, double y_track,
                                 const WakeAngleOptions& o) {
  WakeAngleResult res;
  const Eigen::VectorXd nodal = sampler.NodalValues(eta_cell);
  const double x_end = mesh.bbox_min().x();
  for (int side = -1; side <= 1; side += 2) {
    for (int l = 0; l < o.lines; ++l) {
      const double dy = o.y_min_m + (o.y_max_m - o.y_min_m) * l / std::max(1, o.lines - 1);
      const double y = y_track + side * dy;
      std::vector<double> xs, es;
      int hint = -1;
      for (double x = x_bow; x >= x_end; x -= o.sample_spacing_m) {
        const std::optional<double> e = sampler.Sample(nodal, {x, y}, &hint);
        if (!e) {
          if (xs.empty()) continue;
          break;
        }
        xs.push_back(x);
        es.push_back(*e);
      }
      if (es.size() < 5) continue;
      const double emax = *std::max_element(es.begin(), es.end());
      if (!(emax > 0)) continue;
      size_t k = 0;
      while (k < es.size() && es[k] < o.threshold * emax) ++k;
      while (k + 1 < es.size() && es[k + 1] >= es[k]) ++k;
      if (k == 0 || k + 1 >= es.size()) continue;
      // Parabola through (k-1, k, k+1): vertex offset in samples.
      const double a = es[k - 1], b = es[k], c = es[k + 1];
      const double denom = a - 2 * b + c;
      const double off = denom != 0 ? 0.5 * (a - c) / denom : 0.0;
      double xc = xs[k] - off * o.sample_spacing_m;
      if (o.method == WakeAngleOptions::Method::kLobeCentroid) {
        // Lobe: where eta stays above 5 % of the crest (the water ahead of
        // the front is not exactly at rest).
        const double floor = 0.05 * es[k];
        size_t lo = k, hi = k;
        while (lo > 0 && es[lo - 1] > floor) --lo;
        while (hi + 1 < es.size() && es[hi + 1] > floor) ++hi;
        if (lo == 0 || hi + 1 == es.size()) continue;  // lobe cut by the scan ends
        double m0 = 0, m1 = 0;
        for (size_t q = lo; q <= hi; ++q) {
          m0 += es[q];
          m1 += es[q] * xs[q];
        }
        xc = m1 / m0;
      }
      res.crests_m.push_back({dy, xc});
    }
  }
  res.crest_points = static_cast<int>(res.crests_m.size());
  if (res.crest_points < 3) {
    res.message = fmt::format("only {} crest points found in |y| in [{}, {}] m", res.crest_points,
                              o.y_min_m, o.y_max_m);
    return res;
  }
  double sy = 0, sx = 0, syy = 0, sxy = 0;
  for (const auto& p : res.crests_m) {
    sy += p[0];
    sx += p[1];
    syy += p[0] * p[0];
    sxy += p[0] * p[1];
  }
  const double n = res.crest_points;
  const double slope = (n * sxy - sy * sx) / (n * syy - sy * sy);
  const double icpt = (sx - slope * sy) / n;
  double ss = 0;
  for (const auto& p : res.crests_m) {
    const double r = (p[1] - (icpt + slope * p[0])) / std::sqrt(1 + slope * slope);
    ss += r * r;
  }
  res.fit_rms_m = std::sqrt(ss / n);
  if (!(slope < 0)) {
    res.message = fmt::format("crest line slope dx/d|y| = {:.4g} is not negative", slope);
    return res;
  }
  res.half_angle_deg = std::atan(-1.0 / slope) * 180.0 / M_PI;
  res.ok = true;
  return res;
}

}  // namespace rowflow
