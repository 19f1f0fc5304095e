// The Wigley hull, the standard test hull of wave-resistance studies: the
// parabolic form y = +-(B/2) (1 - xi^2) (1 - zeta^2), xi = 2 x / L,
// zeta = z_w / T, for -T <= z_w <= 0 below the design waterline z_w = 0,
// wall-sided up to the deck plane a freeboard f above it. As a depth below
// the deck (HullShape's r_hat, body axes of hull/hull_shape.h, the origin
// amidships on the deck plane):
//   r_hat(x, y) = -f - T sqrt(1 - |y| / b(x)),  b(x) = (B/2)(1 - xi^2),
// for |y| < b(x), and 0 outside the waterplane (the deck). The sections meet
// at the keel in a crease and turn vertical at the waterline; the gradient
// is capped there as for the other shapes.
#pragma once

#include "solver/hull/hull_shape.h"

namespace rowflow {

class WigleyHull final : public HullShapeFromDepth<WigleyHull> {
 public:
  // The standard form: L / B = 10, L / T = 16, here L = 2.5 m; freeboard
  // f = T / 2 (above the design waterline, out of the water when it floats
  // there).
  WigleyHull(double length_m = 2.5, double breadth_m = 0.25, double draft_m = 0.15625,
             double freeboard_m = 0.078125);
  Eigen::Vector2d footprint_min_m() const override { return {-0.5 * length_m_, -0.5 * breadth_m_}; }
  Eigen::Vector2d footprint_max_m() const override { return {0.5 * length_m_, 0.5 * breadth_m_}; }
  double max_depth_m() const override { return freeboard_m_ + draft_m_; }
  // Exact: with the water a freeboard F below the deck, the walls' prism
  // (2BL/3)(f - F) when F < f, plus the parabolic body below the water.
  double DisplacedVolume_m3(double freeboard_m) const override;
  // Wetted surface below the design waterline, m^2 (both sides), by
  // Gauss-Legendre quadrature of the smooth parametric skin: the reference
  // area of C_w = R_w / (rho U^2 S / 2). 0.14884 L^2 for the standard form.
  std::optional<double> DesignWettedArea_m2() const override;
  double length_m() const { return length_m_; }
  double freeboard_m() const { return freeboard_m_; }
  std::string name() const override { return "wigley"; }

 private:
  friend class HullShapeFromDepth<WigleyHull>;
  template <typename T>
  T DepthT(const T& x, const T& y, T* gx, T* gy) const;
  double length_m_, breadth_m_, draft_m_, freeboard_m_;
};

}  // namespace rowflow
