// The paper's test hull (section 4.1): the lower half of an ellipsoid with
// length L, breadth B and height H, r_hat = -H sqrt(1 - (2x/L)^2 - (2y/B)^2).
#pragma once

#include "solver/hull/hull_shape.h"

namespace rowflow {

class SemiEllipsoidHull final : public HullShapeFromDepth<SemiEllipsoidHull> {
 public:
  // Paper defaults: L = 6 m, B = 0.8 m, H = 0.6 m.
  SemiEllipsoidHull(double length_m = 6.0, double breadth_m = 0.8, double height_m = 0.6);
  Eigen::Vector2d footprint_min_m() const override { return {-a_, -b_}; }
  Eigen::Vector2d footprint_max_m() const override { return {a_, b_}; }
  double max_depth_m() const override { return c_; }
  // Exact: the cap of height d = H - freeboard, pi a b (d^2 / c - d^3 / (3 c^2)).
  double DisplacedVolume_m3(double freeboard_m) const override;
  std::string name() const override { return "semi_ellipsoid"; }

 private:
  friend class HullShapeFromDepth<SemiEllipsoidHull>;
  // r_hat and (when gx, gy are not null) its gradient (HullShapeFromDepth).
  template <typename T>
  T DepthT(const T& x, const T& y, T* gx, T* gy) const;
  double a_, b_, c_;  // semi-axes, metres
};

}  // namespace rowflow
