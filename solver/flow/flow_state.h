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
};

}  // namespace rowflow
