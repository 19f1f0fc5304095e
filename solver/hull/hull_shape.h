// Hull geometry in the body frame (paper section 3): the skin is the surface
// z_b = r_hat(x_b, y_b) <= 0 below the deck plane z_b = 0, extended with
// r_hat = 0 outside the waterplane footprint B (the continuous extension the
// paper asks for). Body axes: x_b toward the bow, y_b to port, z_b up;
// origin at the hull's reference point on the deck plane.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

namespace rowflow {

class HullShape {
 public:
  virtual ~HullShape() = default;
  // r_hat(x_b, y_b) in metres (<= 0), and its gradient (dr/dx_b, dr/dy_b).
  virtual double Depth(double x_b_m, double y_b_m, Eigen::Vector2d* gradient) const = 0;
  // Axis-aligned bounding box of the footprint B in body coordinates, metres.
  virtual Eigen::Vector2d footprint_min_m() const = 0;
  virtual Eigen::Vector2d footprint_max_m() const = 0;
  // Largest depth below the deck plane, metres (> 0).
  virtual double max_depth_m() const = 0;
  // Volume displaced, m^3, when the deck plane sits level at `freeboard_m`
  // above still water: the integral over B of max(0, -freeboard_m - r_hat).
  // Exact where known, else by fine quadrature.
  virtual double DisplacedVolume_m3(double freeboard_m) const;
  virtual std::string name() const = 0;
};

}  // namespace rowflow
