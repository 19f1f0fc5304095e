// Hull geometry in the body frame (paper section 3): the skin is the surface
// z_b = r_hat(x_b, y_b) <= 0 below the deck plane z_b = 0, extended with
// r_hat = 0 outside the waterplane footprint B (the continuous extension the
// paper asks for). Body axes: x_b toward the bow, y_b to port, z_b up;
// origin at the hull's reference point on the deck plane.
#pragma once

#include <ceres/jet.h>

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>

namespace rowflow {

class HullShape {
 public:
  virtual ~HullShape() = default;
  // r_hat(x_b, y_b) in metres (<= 0), and its gradient (dr/dx_b, dr/dy_b).
  virtual double Depth(double x_b_m, double y_b_m, Eigen::Vector2d* gradient) const = 0;
  // d/dx_b of that gradient, (d^2 r/dx_b^2, d/dx_b dr/dy_b) in 1/m: the
  // derivative of the gradient as Depth computes it (caps included), for the
  // pose derivatives of Psi's slopes (hull/hull_pose.h). Each shape writes
  // its depth once for any scalar type and takes this from forward-mode
  // (ceres::Jet) evaluation.
  virtual Eigen::Vector2d GradientDx(double x_b_m, double y_b_m) const = 0;
  // Axis-aligned bounding box of the footprint B in body coordinates, metres.
  virtual Eigen::Vector2d footprint_min_m() const = 0;
  virtual Eigen::Vector2d footprint_max_m() const = 0;
  // Largest depth below the deck plane, metres (> 0).
  virtual double max_depth_m() const = 0;
  // Volume displaced, m^3, when the deck plane sits level at `freeboard_m`
  // above still water: the integral over B of max(0, -freeboard_m - r_hat).
  // Exact where known, else by fine quadrature.
  virtual double DisplacedVolume_m3(double freeboard_m) const;
  // Wetted surface at the design waterline, m^2 (both sides): the reference
  // area of resistance coefficients; nullopt where the shape does not know it.
  virtual std::optional<double> DesignWettedArea_m2() const { return std::nullopt; }
  virtual std::string name() const = 0;
};

// A shape whose depth is written once as Shape::DepthT<T>(x, y, gx, gy)
// (the gradient filled when gx, gy are not null) for T = double and
// DepthJet (each shape instantiates both in its .cc): Depth and GradientDx
// come from it.
using DepthJet = ceres::Jet<double, 1>;
template <class Shape>
class HullShapeFromDepth : public HullShape {
 public:
  double Depth(double x_b_m, double y_b_m, Eigen::Vector2d* gradient) const final {
    const Shape& shape = static_cast<const Shape&>(*this);
    if (!gradient) return shape.template DepthT<double>(x_b_m, y_b_m, nullptr, nullptr);
    return shape.template DepthT<double>(x_b_m, y_b_m, &gradient->x(), &gradient->y());
  }
  Eigen::Vector2d GradientDx(double x_b_m, double y_b_m) const final {
    DepthJet gx, gy;
    static_cast<const Shape&>(*this).template DepthT<DepthJet>(DepthJet(x_b_m, 0), DepthJet(y_b_m),
                                                               &gx, &gy);
    return {gx.v[0], gy.v[0]};
  }
};

}  // namespace rowflow
