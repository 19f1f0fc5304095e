#include "solver/hull/racing_shell_hull.h"


#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rowflow {

namespace {

// Intervals of the composite Simpson rule along the hull (even). The
// integrand is smooth after the change of variable in FamilyVolume_m3;
// 2048 intervals agree with 8192 to about 1e-13 relative.
constexpr int kSimpsonIntervals = 2048;

// Area of the unit disc below a chord at distance h in [0, 1] below the
// centre: pi / 2 at h = 0, vanishing like (1 - h)^(3/2) at h = 1.
double UnitSegmentArea(double h) { return std::acos(h) - h * std::sqrt(1.0 - h * h); }

// Displaced volume of the family, m^3, with the deck plane level at
// `freeboard_m` above still water: along x the section area is the elliptic
// segment below the waterline, plus the column 2 b(x) (-freeboard) over the
// deck when it is awash (the HullShape definition). The wetted length ends
// where D(x) = max(freeboard, 0); with s = |x| / (half that length), s =
// 3 v^2 - 2 v^3 absorbs both the (1 - s)^(3/2) decay there and the |x|^p
// kink at midships into a smooth integrand in v.
double FamilyVolume_m3(const RacingShellParameters& shape, double freeboard_m) {
  const double keel_m = shape.keel_depth_m, b0_m = shape.deck_half_breadth_m;
  const double keel_above_water_m = std::max(freeboard_m, 0.0);
  const double deck_awash_m = std::max(-freeboard_m, 0.0);
  // 1 - g(x) where the keel meets the water (1 when the deck is awash).
  const double wet_fraction = 1.0 - std::min(keel_above_water_m / keel_m, 1.0);
  if (wet_fraction <= 0.0) return 0.0;
  const double p = shape.fullness_exponent;
  const double wet_half_length_m = 0.5 * shape.deck_length_m * std::pow(wet_fraction, 1.0 / p);

  // The endpoints carry ds/dv = 0 and are left out.
  const double dv = 1.0 / kSimpsonIntervals;
  double sum = 0.0;
  for (int i = 1; i < kSimpsonIntervals; ++i) {
    const double v = i * dv;
    const double s = v * v * (3.0 - 2.0 * v);
    const double g = 1.0 - wet_fraction * std::pow(s, p);  // > 0 for s < 1
    const double h = std::min(keel_above_water_m / (keel_m * g), 1.0);
    const double section_m2 =
        b0_m * std::sqrt(g) * (keel_m * g * UnitSegmentArea(h) + 2.0 * deck_awash_m);
    sum += (i % 2 ? 4.0 : 2.0) * section_m2 * 6.0 * v * (1.0 - v);
  }
  return 2.0 * wet_half_length_m * sum * dv / 3.0;
}

void RequirePositive(const char* key, double value) {
  if (!(value > 0.0 && std::isfinite(value)))
    throw std::invalid_argument(
        fmt::format("racing shell fit: {} = {} must be positive and finite", key, value));
}

// Published dimensions (design waterline, fresh water).
// Single: Empacher single scull, as given in the rowflow hull brief (after
// the performance-prediction series of L. Lazauskas, Univ. of Adelaide,
// cyberiad.net/library/rowing/stroke).
// Eight: Vespoli D hull, Lazauskas, cyberiad.net/library/rowing/stroke/sres8.htm
// (lines from King Boatworks): 0.863 m^3 there, 0.862 m^3 here as briefed.
constexpr RacingShellDimensions kEmpacherSingle{0.104, 7.93, 0.274, 0.101};
constexpr RacingShellDimensions kEight{0.862, 17.22, 0.554, 0.193};

}  // namespace

RacingShellHull RacingShellHull::Fit(const RacingShellDimensions& d) {
  RequirePositive("displaced_volume_m3", d.displaced_volume_m3);
  RequirePositive("waterline_length_m", d.waterline_length_m);
  RequirePositive("waterline_beam_m", d.waterline_beam_m);
  RequirePositive("draft_m", d.draft_m);
  RequirePositive("freeboard_per_draft", d.freeboard_per_draft);

  const double freeboard_m = d.freeboard_per_draft * d.draft_m;
  const double keel_m = d.draft_m + freeboard_m;
  const double h0 = freeboard_m / keel_m;  // waterline depth / keel depth at midships
  const double b0_m = 0.5 * d.waterline_beam_m / std::sqrt(1.0 - h0 * h0);
  const auto parameters = [&](double p) {
    return RacingShellParameters{d.waterline_length_m * std::pow(1.0 - h0, -1.0 / p), b0_m, keel_m,
                                 p};
  };
  const auto volume_m3 = [&](double p) { return FamilyVolume_m3(parameters(p), freeboard_m); };

  const double min_volume_m3 = volume_m3(kMinFullnessExponent);
  const double max_volume_m3 = volume_m3(kMaxFullnessExponent);
  if (!(d.displaced_volume_m3 >= min_volume_m3 && d.displaced_volume_m3 <= max_volume_m3)) {
    const double box_m3 = d.waterline_length_m * d.waterline_beam_m * d.draft_m;
    throw std::invalid_argument(fmt::format(
        "racing shell fit: displaced_volume_m3 = {} is outside the feasible range [{:.5g}, "
        "{:.5g}] m^3 for waterline_length_m = {}, waterline_beam_m = {}, draft_m = {} and "
        "freeboard {} m (block coefficient V / (L B T) = {:.4f}, feasible [{:.4f}, {:.4f}] with "
        "the fullness exponent in [{}, {}])",
        d.displaced_volume_m3, min_volume_m3, max_volume_m3, d.waterline_length_m,
        d.waterline_beam_m, d.draft_m, freeboard_m, d.displaced_volume_m3 / box_m3,
        min_volume_m3 / box_m3, max_volume_m3 / box_m3, kMinFullnessExponent,
        kMaxFullnessExponent));
  }
  // The volume grows monotonically with p: bisection in log p.
  double lo = kMinFullnessExponent, hi = kMaxFullnessExponent;
  while (hi - lo > 1e-13 * hi) {
    const double mid = std::sqrt(lo * hi);
    (volume_m3(mid) < d.displaced_volume_m3 ? lo : hi) = mid;
  }
  return RacingShellHull(d, parameters(0.5 * (lo + hi)));
}

RacingShellHull RacingShellHull::EmpacherSingle() { return Fit(kEmpacherSingle); }
RacingShellHull RacingShellHull::Eight() { return Fit(kEight); }

// Coxless quad at 4 x 90 kg crew + 52 kg boat + 4 pairs of sculls x 2.8 kg
// = 423 kg in fresh water: V = 0.423 m^3. Each of L_wl, B_wl, T follows the
// power law through the single and the eight, log X linear in log V:
// X = X_single (V / V_single)^(log(X_eight / X_single) / log(V_eight / V_single)),
// giving L_wl = 13.26 m, B_wl = 0.437 m, T = 0.155 m. (Lazauskas' FISA quad
// by K. Filter, sres4.htm, scaled to 0.456 m^3 is 12.23 m x 0.424 m x 0.172 m:
// real quads are shorter and deeper than this interpolation.)
RacingShellHull RacingShellHull::Quad() { return Interpolated(0.423); }

// Double (and pair) at 2 x 90 kg + 27 kg + 2 pairs of sculls x 2.8 kg =
// 218 kg: V = 0.218 m^3, by the same power law: L_wl = 10.4 m, B_wl =
// 0.36 m, T = 0.128 m.
RacingShellHull RacingShellHull::Double() { return Interpolated(0.218); }

RacingShellHull RacingShellHull::Interpolated(double volume_m3) {
  const double log_volume_ratio =
      std::log(volume_m3 / kEmpacherSingle.displaced_volume_m3) /
      std::log(kEight.displaced_volume_m3 / kEmpacherSingle.displaced_volume_m3);
  const auto interpolate = [&](double single, double eight) {
    return single * std::pow(eight / single, log_volume_ratio);
  };
  return Fit({volume_m3, interpolate(kEmpacherSingle.waterline_length_m, kEight.waterline_length_m),
              interpolate(kEmpacherSingle.waterline_beam_m, kEight.waterline_beam_m),
              interpolate(kEmpacherSingle.draft_m, kEight.draft_m)});
}

Eigen::Vector2d RacingShellHull::footprint_min_m() const {
  return {-0.5 * parameters_.deck_length_m, -parameters_.deck_half_breadth_m};
}
Eigen::Vector2d RacingShellHull::footprint_max_m() const {
  return {0.5 * parameters_.deck_length_m, parameters_.deck_half_breadth_m};
}

template <typename T>
T RacingShellHull::DepthT(const T& x, const T& y, T* gx, T* gy) const {
  using std::abs;
  using std::max;
  using std::pow;
  using std::sqrt;
  if (gx) *gx = *gy = T(0.0);
  const double p = parameters_.fullness_exponent, keel_m = parameters_.keel_depth_m;
  const double b0_m = parameters_.deck_half_breadth_m;
  const T t = 2.0 * x / parameters_.deck_length_m;
  if (abs(t) >= 1.0) return T(0.0);
  // Outside the deck's half-breadth b0 >= b(x) the depth is 0 whatever x:
  // the cheap test first (most samples of the cells near the hull).
  if ((y / b0_m) * (y / b0_m) >= 1.0) return T(0.0);
  const T at = abs(t), at_p = pow(at, p);  // |2x/L|^p, once per call
  const T g = 1.0 - at_p;
  const T eta2 = (y / b0_m) * (y / b0_m) / g;  // (y / b(x))^2
  if (eta2 >= 1.0) return T(0.0);
  const T root = sqrt(1.0 - eta2);
  if (gx) {
    // With rho = sqrt(1 - (y/b)^2): dr/dx = -D0 g' (rho + (1 - rho^2) / (2 rho)),
    // dr/dy = D0 y / (b0^2 rho); rho is capped where the skin turns vertical
    // at the deck edge (above water in any floating pose).
    const T capped = max(root, T(1e-3));
    const T dg_dx = at > 0.0 ? T(-p * (at_p / at) * (double((t > 0.0) - (t < 0.0))) * 2.0 /
                                   parameters_.deck_length_m)
                             : T(0.0);
    *gx = -keel_m * dg_dx * (root + 0.5 * eta2 / capped);
    *gy = keel_m * y / (b0_m * b0_m * capped);
  }
  return -keel_m * g * root;
}

template double RacingShellHull::DepthT<double>(const double&, const double&, double*, double*) const;
template DepthJet RacingShellHull::DepthT<DepthJet>(const DepthJet&, const DepthJet&, DepthJet*,
                                          DepthJet*) const;

double RacingShellHull::DisplacedVolume_m3(double freeboard_m) const {
  return FamilyVolume_m3(parameters_, freeboard_m);
}

}  // namespace rowflow
