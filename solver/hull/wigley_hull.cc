#include "solver/hull/wigley_hull.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace rowflow {

WigleyHull::WigleyHull(double length_m, double breadth_m, double draft_m, double freeboard_m)
    : length_m_(length_m), breadth_m_(breadth_m), draft_m_(draft_m), freeboard_m_(freeboard_m) {
  if (!(length_m > 0 && breadth_m > 0 && draft_m > 0 && freeboard_m >= 0))
    throw std::invalid_argument(fmt::format(
        "Wigley hull: length_m = {}, breadth_m = {}, draft_m = {} must be > 0 and freeboard_m = "
        "{} >= 0",
        length_m, breadth_m, draft_m, freeboard_m));
}

template <typename T>
T WigleyHull::DepthT(const T& x, const T& y, T* gx, T* gy) const {
  using std::abs;
  using std::max;
  using std::sqrt;
  if (gx) *gx = *gy = T(0.0);
  const T xi = 2.0 * x / length_m_;
  if (xi <= -1.0 || xi >= 1.0) return T(0.0);
  const T b = 0.5 * breadth_m_ * (1.0 - xi * xi);
  const T ay = abs(y);
  if (ay >= b) return T(0.0);
  const T s = 1.0 - ay / b;
  const T root = sqrt(s);
  if (gx) {
    // ds/dx = |y| b' / b^2, ds/dy = -sign(y) / b, with b' = -2 B xi / L;
    // r_hat = -f - T sqrt(s). Capped where the skin turns vertical.
    const T r = max(root, T(1e-3));
    const T db_dx = -2.0 * breadth_m_ * xi / length_m_;
    const double sign_y = y < 0.0 ? -1.0 : 1.0;
    *gx = -draft_m_ * (ay * db_dx / (b * b)) / (2.0 * r);
    *gy = draft_m_ * sign_y / (2.0 * b * r);
  }
  return -freeboard_m_ - draft_m_ * root;
}

template double WigleyHull::DepthT<double>(const double&, const double&, double*, double*) const;
template DepthJet WigleyHull::DepthT<DepthJet>(const DepthJet&, const DepthJet&, DepthJet*,
                                               DepthJet*) const;

double WigleyHull::DisplacedVolume_m3(double freeboard_m) const {
  const double waterplane_m2 = 2.0 * breadth_m_ * length_m_ / 3.0;
  const double t = draft_m_;
  if (freeboard_m < freeboard_m_) {
    const double walls = waterplane_m2 * (std::min(freeboard_m_, freeboard_m_ - freeboard_m));
    return walls + waterplane_m2 * 2.0 * t / 3.0;
  }
  // Water a below the design waterline: the area at z_w is
  // (2BL/3)(1 - z_w^2 / T^2), integrated from -T to -a.
  const double a = std::min(freeboard_m - freeboard_m_, t);
  return waterplane_m2 * ((t - a) - (t * t * t - a * a * a) / (3.0 * t * t));
}

std::optional<double> WigleyHull::DesignWettedArea_m2() const {
  // Parametric skin y = b(x) (1 - zeta^2) over x in (-L/2, L/2), z_w in
  // (-T, 0); dS = sqrt(1 + y_x^2 + y_z^2) dx dz, two sides. The integrand
  // is smooth: Gauss-Legendre on 48 x 48 points.
  constexpr int n = 48;
  std::vector<double> node(n), weight(n);
  for (int i = 0; i < n; ++i) {
    // Newton on P_n from the Chebyshev guess.
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 0.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      const double step = p1 / dp;
      z -= step;
      if (std::abs(step) < 1e-15) break;
    }
    node[i] = z;
    weight[i] = 2.0 / ((1.0 - z * z) * dp * dp);
  }
  double s = 0.0;
  for (int i = 0; i < n; ++i) {
    const double xi = node[i];                    // 2 x / L in (-1, 1)
    const double b = 0.5 * breadth_m_ * (1.0 - xi * xi);
    const double db_dx = -2.0 * breadth_m_ * xi / length_m_;
    for (int k = 0; k < n; ++k) {
      const double zeta = -0.5 * (node[k] + 1.0);  // z_w / T in (-1, 0)
      const double y_x = db_dx * (1.0 - zeta * zeta);
      const double y_z = -2.0 * b * zeta / draft_m_;
      s += weight[i] * weight[k] * std::sqrt(1.0 + y_x * y_x + y_z * y_z);
    }
  }
  // Jacobian (L/2)(T/2) of the map from (-1, 1)^2; two sides.
  return 2.0 * s * 0.5 * length_m_ * 0.5 * draft_m_;
}

}  // namespace rowflow
