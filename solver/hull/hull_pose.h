// Pose of the hull in the vertical symmetry plane (paper section 2.3:
// S_x, S_z, phi) and the map from pose and shape to the constraint surface
// Psi(x, y) of section 3.
#pragma once

#include <Eigen/Core>

#include "solver/hull/hull_shape.h"

namespace rowflow {

// World axes: x along the course (the boat moves toward +x), y to port, z up.
// Pitch is positive bow-up. (The paper's body x_b points from bow to stern;
// we point it to the bow so that surge speed is positive.)
struct HullPose {
  double x_m = 0.0;       // S_x: world x of the hull reference point
  double y_m = 0.0;       // lateral position (fixed; motion is planar)
  double z_m = 0.0;       // S_z: height of the deck plane at the reference point
  double pitch_rad = 0.0; // phi
};

// Psi(x, y) = world height of the hull skin above (x, y), with its gradient
// (dPsi/dx, dPsi/dy). Solves x - S_x = x_b cos(phi) - r_hat(x_b) sin(phi) for
// x_b to round-off by Newton steps (by the fixed point x_b = (dx + r sin) /
// cos where the skin is steep; at most six iterations), then
// Psi = S_z + x_b sin(phi) + r_hat cos(phi).
double EvaluatePsi(const HullShape& shape, const HullPose& pose, double x_m, double y_m,
                   Eigen::Vector2d* gradient);

// Psi, its slope and their derivatives with respect to the pose (S_x, S_z,
// phi) at a fixed world point (the lateral position held): what moves the
// constraint and turns the pressure's direction when the body moves. With
// D = cos(phi) - r_x sin(phi) and h = Psi - S_z,
//   dPsi/dpose   = (-psi_x, 1, (x - S_x) + psi_x h),
//   dpsi_x/dpose = (-r_xx / D^3, 0, 1 + psi_x^2 + r_xx h / D^3),
// (psi_y likewise), r_xx from HullShape::GradientDx.
struct PsiPoseDerivatives {
  double psi_m = 0.0;
  Eigen::Vector2d gradient = Eigen::Vector2d::Zero();  // (dPsi/dx, dPsi/dy)
  Eigen::Vector3d dpsi_dpose = Eigen::Vector3d::Zero();  // m/m, m/m, m/rad
  Eigen::Matrix<double, 2, 3> dgradient_dpose = Eigen::Matrix<double, 2, 3>::Zero();
};
PsiPoseDerivatives EvaluatePsiPoseDerivatives(const HullShape& shape, const HullPose& pose,
                                              double x_m, double y_m);

}  // namespace rowflow
