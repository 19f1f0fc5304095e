// The floating body's degrees of freedom solved inside the constrained
// elevation step (the stable coupling of issue 3: the added mass of a
// racing shell exceeds its own mass several times, which the paper's
// explicit scheme of section 4 cannot carry).
//
// Over one step the constraint surface is linearized in the body's unknown
// displacement delta (m degrees of freedom, m <= 3) about the predicted pose
// at which the hull samples were taken:
//   Psi_q(delta) = Psi_q* + sum_j psi_sensitivity_qj delta_j,
// and the body's discrete equations of motion (body/planar_body.h) are
// linear in delta with the hull pressure implicit:
//   jacobian delta + residual0 = pressure_scale sum_q (A_i / Q) (H_i - Psi_q)^+ force_arm_qj.
// ActiveSetSolver then solves for (H, delta) together by semismooth Newton;
// the body block enters through an m x m Schur complement (m extra solves
// with the Newton matrix per iteration).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace rowflow {

struct BodyCoupling {
  int num_dofs = 0;                     // m
  std::vector<double> psi_sensitivity;  // per hull sample (HullSamples order), m values
  std::vector<double> force_arm;        // per hull sample, m values (1, moment arm, ...)
  Eigen::MatrixXd jacobian;             // m x m
  Eigen::VectorXd residual0;            // m
  double pressure_scale = 0.0;          // multiplies (A_i/Q)(H - Psi)^+, metres of head -> rows
  Eigen::VectorXd delta;                // out: the solved displacement (from 0), m
};

}  // namespace rowflow
