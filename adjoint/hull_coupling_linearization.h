// The hull's side of the coupled body block (adjoint/flow_step_linearization.h,
// CoupledBodyBlock) at a pose: how the Psi samples move with the body's free
// degrees of freedom, the pressure's arms (contact/body_coupling.h: 1 for
// heave, -psi_x for surge, (x - O_x) + psi_x (Psi - O_z) for pitch about O)
// and the arms' derivatives, from Psi's pose derivatives (hull/hull_pose.h).
// The degrees of freedom are indices into (S_x, S_z, phi); in the
// boat-fixed frame the hull does not move across the mesh with S_x.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "adjoint/flow_step_linearization.h"
#include "solver/contact/hull_samples.h"
#include "solver/hull/hull_pose.h"

namespace rowflow::adjoint {

struct HullCouplingGeometry {
  // samples x m each (HullSamples order); force_arm_derivative samples x m^2
  // (column a m + b: d arm_a / dq_b); force_arm_origin samples x 2m (column
  // 2a + c: d arm_a / dO_c, O = (O_x, O_z) the moment's reference point).
  Eigen::MatrixXd psi_sensitivity, force_arm, force_arm_derivative, force_arm_origin;
};

// At `pose` (computational frame) for the samples' points; the samples'
// psi_m and grad_psi are those at `pose`. needed (optional, one flag per
// sample): only those rows are filled (the pressed samples: the coupled
// block uses no others), the rest are zero.
HullCouplingGeometry LinearizeHullCoupling(const HullShape& shape, const HullPose& pose,
                                           const HullSamples& samples, const std::vector<int>& dofs,
                                           bool boat_fixed, const Eigen::Vector2d& origin_xz_m,
                                           const std::vector<char>* needed = nullptr);

}  // namespace rowflow::adjoint
