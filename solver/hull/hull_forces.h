// Force and pitch moment of the water on the hull from the hull pressure
// (paper section 3), with the quadrature of the constraint itself: every Psi
// sample q of cell i carries area A_i / Q and pressure lambda_q =
// g (H_i - Psi_q)^+, so the force is consistent with the discrete volume.
// Sign (the hull bottom is z = Psi with water below it):
//   F = rho sum_q (A_i / Q) lambda_q (-dPsi/dx, -dPsi/dy, 1).
// (The paper prints the normal with the horizontal components reversed,
// which would turn wave resistance into thrust.)
#pragma once

#include <Eigen/Core>

#include "solver/contact/hull_samples.h"

namespace rowflow {

struct HullLoads {
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();  // world axes (x forward, z up)
  // Pitch moment about `reference`, positive bow-up:
  // sum (x - x_ref) F_z - (z - z_ref) F_x.
  double pitch_moment_Nm = 0.0;
  double wetted_plan_area_m2 = 0.0;  // area of the samples in contact
  // Skin area in contact: sum (A_i / Q) sqrt(1 + |grad Psi|^2) S5(d_q / d_w)
  // over them, d_q = H_i - Psi_q the sample's depth under the water and S5
  // the quintic smooth step (linalg/smooth_step.h) over the waterline depth
  // scale d_w: a sample's skin is wetted gradually, so that the area (and
  // the friction drag on it) is continuous as samples touch and leave the
  // water. 0 for d_w: the plain sum, which jumps by a sample's area.
  double wetted_area_m2 = 0.0;
  double displaced_volume_m3 = 0.0;  // sum (A_i / Q) (H_i - Psi_q)^+
};

HullLoads ComputeHullLoads(const HullSamples& samples, const Eigen::VectorXd& area_m2,
                           const Eigen::VectorXd& head_m, double gravity_m_s2,
                           double density_kg_m3, const Eigen::Vector2d& reference_xz_m,
                           double waterline_depth_scale_m = 0.0);

}  // namespace rowflow
