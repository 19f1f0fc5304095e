#include "solver/hull/semi_ellipsoid_hull.h"

#include <algorithm>

#include <cmath>
#include <stdexcept>

namespace rowflow {

SemiEllipsoidHull::SemiEllipsoidHull(double length_m, double breadth_m, double height_m)
    : a_(0.5 * length_m), b_(0.5 * breadth_m), c_(height_m) {
  if (!(a_ > 0 && b_ > 0 && c_ > 0))
    throw std::invalid_argument("semi-ellipsoid hull: length, breadth and height must be > 0");
}

template <typename T>
T SemiEllipsoidHull::DepthT(const T& x, const T& y, T* gx, T* gy) const {
  using std::max;
  using std::sqrt;
  const T s = 1.0 - (x / a_) * (x / a_) - (y / b_) * (y / b_);
  if (s <= 0.0) {
    if (gx) *gx = *gy = T(0.0);
    return T(0.0);
  }
  const T root = sqrt(s);
  if (gx) {
    // Capped where the skin turns vertical at the deck edge (above water in
    // any floating pose); the cap keeps forces finite.
    const T r = max(root, T(1e-3));
    *gx = c_ * x / (a_ * a_ * r);
    *gy = c_ * y / (b_ * b_ * r);
  }
  return -c_ * root;
}

template double SemiEllipsoidHull::DepthT<double>(const double&, const double&, double*, double*) const;
template DepthJet SemiEllipsoidHull::DepthT<DepthJet>(const DepthJet&, const DepthJet&, DepthJet*,
                                          DepthJet*) const;

double SemiEllipsoidHull::DisplacedVolume_m3(double freeboard_m) const {
  const double d = std::clamp(c_ - freeboard_m, 0.0, c_);
  return M_PI * a_ * b_ * (d * d / c_ - d * d * d / (3.0 * c_ * c_));
}

}  // namespace rowflow
