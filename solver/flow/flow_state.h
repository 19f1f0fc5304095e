// The discrete unknowns of the hydrostatic model at one time level.
// Ownership: plain value type; the time loop owns the current state.
#pragma once

#include <Eigen/Core>

namespace rowflow {

struct FlowState {
  double time_s = 0.0;
  // Per cell (P0): head H = eta + lambda / g, free surface eta (mean water
  // level in the cell; eta <= Psi under the hull) and hull pressure over
  // density lambda >= 0 (paper eq. 5: p = g (eta - z) + lambda), m^2/s^2.
  Eigen::VectorXd head_m, eta_m, lambda_m2_s2;
  // Edge-normal velocity per layer (lowest-order Raviart-Thomas dofs),
  // num_layers x num_edges, relative to the computational frame, along
  // Mesh::edge_normal. Layer 0 is at the bottom.
  Eigen::MatrixXd u_m_s;
  // Vertical velocity at the top of each layer, num_layers x num_cells,
  // from continuity (diagnostic).
  Eigen::MatrixXd w_m_s;
  // Hydrodynamic pressure over density q on the layer interfaces (paper
  // eq. 10; flow/nonhydrostatic_correction.h), (num_layers + 1) x
  // num_cells, row 0 the bottom, row num_layers the surface (zero there but
  // under the hull), m^2/s^2. Empty in the hydrostatic model. Diagnostic:
  // the next step does not need it (the correction is not incremental).
  Eigen::MatrixXd q_m2_s2;
};

// The hull pressure as a head per cell, m: H = eta + lambda / g, plus q_N / g
// where the correction step added its share under the hull (q non-empty).
inline Eigen::VectorXd HullPressureHead(const FlowState& s, double gravity_m_s2) {
  if (s.q_m2_s2.size() == 0) return s.head_m;
  return s.head_m + s.q_m2_s2.row(s.q_m2_s2.rows() - 1).transpose() / gravity_m_s2;
}

}  // namespace rowflow
