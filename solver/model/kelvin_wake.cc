#include "solver/model/kelvin_wake.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

namespace rowflow {

namespace {

// Samples in [0, length] at `spacing` (both ends included when length is a
// multiple of spacing).
int SampleCount(double length, double spacing) {
  return static_cast<int>(std::floor(length / spacing + 1e-9)) + 1;
}

// Upper bound on the envelope samples of one measurement (time guard).
constexpr double kMaxEnvelopeSamples = 1e8;

// Spread (max - min of an envelope, max |eta - mean| on the track) below
// which a signal is flat, as a fraction of its largest value: what remains is
// round-off of a constant field.
constexpr double kFlatEnvelope = 1e-6;

}  // namespace

bool KelvinWakeOptions::IsValid(std::string* error) const {
  auto fail = [&](std::string msg) {
    *error = std::move(msg);
    return false;
  };
  if (!(d_min_m >= 0 && d_min_m <= 1e4))
    return fail(fmt::format("output.kelvin_wake.d_min_m = {} is out of range [0, 10000]", d_min_m));
  if (!(d_max_m > d_min_m && d_max_m <= 1e4))
    return fail(
        fmt::format("output.kelvin_wake.d_max_m = {} must exceed d_min_m = {} and be at most 10000",
                    d_max_m, d_min_m));
  if (!(sections >= 2 && sections <= 1000))
    return fail(
        fmt::format("output.kelvin_wake.sections = {} is out of range [2, 1000]", sections));
  if (!(y_inner_m >= 0 && y_inner_m <= 1e4))
    return fail(
        fmt::format("output.kelvin_wake.y_inner_m = {} is out of range [0, 10000]", y_inner_m));
  if (!(half_width_m > y_inner_m && half_width_m <= 1e4))
    return fail(fmt::format(
        "output.kelvin_wake.half_width_m = {} must exceed y_inner_m = {} and be at most 10000",
        half_width_m, y_inner_m));
  // At least three samples across the band (the parabola) and along the track.
  const double spacing_max = 0.5 * std::min(half_width_m - y_inner_m, d_max_m - d_min_m);
  if (!(sample_spacing_m > 0 && sample_spacing_m <= spacing_max))
    return fail(fmt::format(
        "output.kelvin_wake.sample_spacing_m = {} is out of range (0, {}] (half the shorter of "
        "half_width_m - y_inner_m and d_max_m - d_min_m)",
        sample_spacing_m, spacing_max));
  if (!(envelope_window_m >= 0 && envelope_window_m <= d_max_m - d_min_m))
    return fail(fmt::format(
        "output.kelvin_wake.envelope_window_m = {} is out of range [0, {}] (d_max_m - d_min_m)",
        envelope_window_m, d_max_m - d_min_m));
  if (!(flank_baseline_m > 0 && flank_baseline_m <= half_width_m - y_inner_m))
    return fail(fmt::format("output.kelvin_wake.flank_baseline_m = {} is out of range (0, {}] (half_width_m - y_inner_m)",
                            flank_baseline_m, half_width_m - y_inner_m));
  if (cusp != "outermost_maximum" && cusp != "outer_flank")
    return fail(fmt::format(
        "output.kelvin_wake.cusp = \"{}\" is not one of \"outermost_maximum\", \"outer_flank\"", cusp));
  if (!(threshold >= 0.01 && threshold <= 0.99))
    return fail(
        fmt::format("output.kelvin_wake.threshold = {} is out of range [0.01, 0.99]", threshold));
  const double samples = 2.0 * sections * SampleCount(half_width_m - y_inner_m, sample_spacing_m) *
                         SampleCount(envelope_window_m, sample_spacing_m);
  if (samples > kMaxEnvelopeSamples)
    return fail(fmt::format(
        "output.kelvin_wake.sample_spacing_m = {} gives {:.3g} envelope samples (limit {:.0e})",
        sample_spacing_m, samples, kMaxEnvelopeSamples));
  return true;
}

KelvinWakeResult MeasureKelvinWake(const Mesh& mesh, const CellFieldSampler& sampler,
                                   const Eigen::VectorXd& eta_cell, double x_ref, double y_track,
                                   const KelvinWakeOptions& o) {
  KelvinWakeResult res;
  std::string error;
  if (!o.IsValid(&error)) {
    res.message = error;
    return res;
  }
  if (eta_cell.size() != mesh.num_cells()) {
    res.message = fmt::format("eta has {} values for {} cells", eta_cell.size(), mesh.num_cells());
    return res;
  }
  const Eigen::VectorXd nodal = sampler.NodalValues(eta_cell);
  const double h = o.sample_spacing_m;
  int hint = -1;
  // First sample outside omega, if any: the measurement needs all of them.
  std::optional<Eigen::Vector2d> outside;
  auto sample = [&](double x, double y) -> double {
    const std::optional<double> e = sampler.Sample(nodal, {x, y}, &hint);
    if (!e) {
      if (!outside) outside = Eigen::Vector2d(x, y);
      return 0.0;
    }
    return *e;
  };
  auto outside_message = [&](const char* what) {
    return fmt::format(
        "{} sample at (x, y) = ({:.4g}, {:.4g}) m is outside the domain (bounding box "
        "[{:.4g}, {:.4g}] x [{:.4g}, {:.4g}] m); reduce d_max_m or half_width_m or move x_ref_m",
        what, outside->x(), outside->y(), mesh.bbox_min().x(), mesh.bbox_max().x(),
        mesh.bbox_min().y(), mesh.bbox_max().y());
  };
  std::vector<std::string> failures;

  // Cusp lines.
  const int ny = SampleCount(o.half_width_m - o.y_inner_m, h);
  const int nx = SampleCount(o.envelope_window_m, h);
  std::vector<double> envelope(ny);
  for (int s = 0; s < o.sections && !outside; ++s) {
    const double d = o.d_min_m + (o.d_max_m - o.d_min_m) * s / (o.sections - 1);
    const double x_centre = x_ref - d;
    for (int side = -1; side <= 1 && !outside; side += 2) {
      for (int j = 0; j < ny; ++j) {
        const double y = y_track + side * (o.y_inner_m + j * h);
        double a = 0.0;
        for (int i = 0; i < nx; ++i)
          a = std::max(a, std::abs(sample(x_centre + (i - 0.5 * (nx - 1)) * h, y)));
        envelope[j] = a;
      }
      if (outside) break;
      const auto [lo, hi] = std::minmax_element(envelope.begin(), envelope.end());
      if (!(*hi > 0) || *hi - *lo <= kFlatEnvelope * *hi) continue;
      if (o.cusp == "outer_flank") {
        if (envelope[ny - 1] >= o.threshold * *hi) continue;  // the flank reaches the band edge
        // The flank starts at the outermost maximum above the threshold (the
        // largest sample when the envelope only falls).
        int start = static_cast<int>(hi - envelope.begin());
        for (int k = ny - 2; k > start; --k)
          if (envelope[k] >= o.threshold * *hi && envelope[k] > envelope[k + 1] && envelope[k] >= envelope[k - 1]) {
            start = k;
            break;
          }
        // Descent over the baseline 2 m samples, centred on sample j.
        const int m = std::max(1, static_cast<int>(std::lround(0.5 * o.flank_baseline_m / h)));
        int best = -1;
        double steepest = 0.0;
        for (int j = std::max(start, m); j + m < ny; ++j) {
          const double descent = envelope[j - m] - envelope[j + m];
          if (descent > steepest) {
            steepest = descent;
            best = j;
          }
        }
        if (best < 0) continue;
        double off = 0.0;
        if (best - m - 1 >= 0 && best + m + 1 < ny) {
          const double a = envelope[best - 1 - m] - envelope[best - 1 + m];
          const double c = envelope[best + 1 - m] - envelope[best + 1 + m];
          const double denom = a - 2 * steepest + c;
          if (denom != 0) off = std::clamp(0.5 * (a - c) / denom, -0.5, 0.5);
        }
        res.cusp_points_m.push_back({d, o.y_inner_m + (best + off) * h});
        continue;
      }
      const double level = o.threshold * *hi;
      // Still rising above the threshold at the outer edge: the outermost
      // maximum lies at or beyond half_width_m.
      if (envelope[ny - 1] >= level && envelope[ny - 1] >= envelope[ny - 2]) continue;
      int k = ny - 2;
      while (k >= 1 && !(envelope[k] >= level && envelope[k] > envelope[k + 1] &&
                         envelope[k] >= envelope[k - 1]))
        --k;
      if (k < 1) continue;
      // Parabola through (k-1, k, k+1): vertex offset in samples.
      const double a = envelope[k - 1], b = envelope[k], c = envelope[k + 1];
      const double denom = a - 2 * b + c;
      const double off = denom != 0 ? 0.5 * (a - c) / denom : 0.0;
      res.cusp_points_m.push_back({d, o.y_inner_m + (k + off) * h});
    }
  }
  res.cusp_points = static_cast<int>(res.cusp_points_m.size());
  if (outside) {
    failures.push_back(outside_message("envelope"));
  } else if (res.cusp_points < 4) {
    failures.push_back(
        fmt::format("only {} cusp points found (at least 4 needed) in {} sections d in [{}, {}] m, "
                    "|y - y_track| in [{}, {}] m, threshold {}",
                    res.cusp_points, o.sections, o.d_min_m, o.d_max_m, o.y_inner_m, o.half_width_m,
                    o.threshold));
  } else {
    double sd = 0, sy = 0, sdd = 0, sdy = 0;
    for (const auto& p : res.cusp_points_m) {
      sd += p[0];
      sy += p[1];
      sdd += p[0] * p[0];
      sdy += p[0] * p[1];
    }
    const double n = res.cusp_points;
    const double det = n * sdd - sd * sd;
    if (!(det > 0)) {
      failures.push_back(
          fmt::format("the {} cusp points all lie at one distance d", res.cusp_points));
    } else {
      const double slope = (n * sdy - sd * sy) / det;
      const double icpt = (sy - slope * sd) / n;
      double ss = 0;
      for (const auto& p : res.cusp_points_m) {
        const double r = p[1] - (icpt + slope * p[0]);
        ss += r * r;
      }
      res.fit_rms_m = std::sqrt(ss / n);
      res.half_angle_deg = std::atan(slope) * 180.0 / M_PI;
      if (!(slope > 0))
        failures.push_back(fmt::format(
            "cusp line slope d|y - y_track|/dd = {:.4g} is not positive (the points approach "
            "the track behind the boat)",
            slope));
    }
  }

  // Transverse waves on the track.
  outside.reset();
  hint = -1;
  const int nt = SampleCount(o.d_max_m - o.d_min_m, h);
  std::vector<double> track(nt);
  for (int i = 0; i < nt && !outside; ++i) track[i] = sample(x_ref - (o.d_min_m + i * h), y_track);
  if (outside) {
    failures.push_back(outside_message("track"));
  } else {
    double mean = 0, eta_max = 0;
    for (double e : track) {
      mean += e;
      eta_max = std::max(eta_max, std::abs(e));
    }
    mean /= nt;
    double r_max = 0;
    for (double& e : track) {
      e -= mean;
      r_max = std::max(r_max, std::abs(e));
    }
    std::vector<double> crossings_m;
    // Below this the track carries no wave: the crossings would be round-off.
    if (r_max > 1e-12 + kFlatEnvelope * eta_max) {
      for (int i = 0; i + 1 < nt; ++i) {
        const double a = track[i], b = track[i + 1];
        if ((a < 0) != (b < 0)) crossings_m.push_back(o.d_min_m + (i + a / (a - b)) * h);
      }
    }
    res.crossings = static_cast<int>(crossings_m.size());
    if (res.crossings < 3) {
      failures.push_back(fmt::format(
          "only {} zero crossings of eta - mean (at least 3 needed) on the track over d in "
          "[{}, {}] m (largest |eta - mean| = {:.3g} m)",
          res.crossings, o.d_min_m, o.d_max_m, r_max));
    } else {
      res.transverse_wavelength_m =
          2.0 * (crossings_m.back() - crossings_m.front()) / (res.crossings - 1);
    }
  }

  res.ok = failures.empty();
  for (const std::string& f : failures) res.message += (res.message.empty() ? "" : "; ") + f;
  return res;
}

}  // namespace rowflow
