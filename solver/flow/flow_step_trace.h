// What one hydrostatic step (flow/hydrostatic_step.h) computed on the way
// from t^n to t^{n+1}, kept when the caller asks for it: the data its
// tangent-linear and adjoint (adjoint/flow_step_linearization.h) need
// besides the state at t^n, so that they differentiate the step the forward
// model ran (the same foot points, layer thicknesses, vertical solves and
// converged heads), with every discrete choice frozen: the number of
// back-tracking sub-steps, the cells the characteristics crossed, the wet
// layers, the open boundaries' regimes and the contact status of each Psi
// sample.
//
// Ownership: plain value type, filled by HydrostaticStep::Advance.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace rowflow {

// The characteristics of the semi-Lagrangian term (flow/semi_lagrangian.h).
// Path p = k * num_edges + j (layer k, edge j) interpolated the velocity at
// points x_0 (the edge midpoint), ..., x_S with x_{s+1} = x_s - h_p v(x_s);
// it ends with the velocity at x_S (kInterior), the exterior velocity
// (kExterior, left through an open boundary) or zero (kZero, wall edges).
struct CharacteristicTrace {
  enum End : signed char { kInterior = 0, kExterior = 1, kZero = 2 };
  std::vector<int> offset;               // per path, into cell/point; size paths + 1
  std::vector<int> cell;                 // cell of each interpolation point
  std::vector<Eigen::Vector2d> point_m;  // the points x_s
  std::vector<double> substep_s;         // h_p, per path
  std::vector<signed char> end;          // per path
  // MacCormack's round trip (flow.semi_lagrangian = "maccormack"; empty
  // otherwise). Path p's forward characteristic interpolated u^n at x_0
  // (the midpoint), ..., x_{S-1} with x_{s+1} = x_s + h_p v(x_s), and the
  // foot value u^ at x_S; forward_offset[p] == forward_offset[p + 1] where
  // the edge kept u^ uncorrected. hat_m_s is u^ (num_layers x num_edges),
  // m/s.
  std::vector<int> forward_offset;               // size paths + 1
  std::vector<int> forward_cell;
  std::vector<Eigen::Vector2d> forward_point_m;  // x_0 .. x_S
  std::vector<double> forward_substep_s;         // h_p, per path
  Eigen::MatrixXd hat_m_s;
  void Clear(int num_paths);
};

struct FlowStepTrace {
  CharacteristicTrace characteristics;
  // The semi-Lagrangian term with the horizontal viscosity added, G of the
  // vertical systems before the frame, sponge and gradient terms
  // (num_layers x num_edges), m/s.
  Eigen::MatrixXd fu_m_s;
  // Bottom-layer velocity relative to the bottom at edge midpoints (mean of
  // the two cells' Perot vectors plus the frame velocity V^n), m/s, and the
  // Chezy coefficient gamma = g sqrt(|u_b|^2 + u_r^2) / C^2 (m/s), per interior edge.
  std::vector<Eigen::Vector2d> bottom_velocity_m_s;
  Eigen::VectorXd friction_gamma_m_s;
  // Open-boundary regime per edge (HydrostaticStep::OpenRegime as int; -1
  // on interior edges).
  std::vector<signed char> boundary_regime;
  // Per pass of the elevation solve (FlowOptions::surface_iterations): the
  // surface the layer thicknesses were taken from, the thicknesses, the
  // vertical solves A^{-1} dZ and A^{-1} G (num_layers x num_edges) and the
  // converged head (per cell).
  struct Pass {
    Eigen::VectorXd eta_depth_m;
    Eigen::MatrixXd dz_m, ainv_dz, ainv_g_m_s;
    Eigen::VectorXd head_m;
  };
  std::vector<Pass> passes;
  // The correction step (flow.pressure = "nonhydrostatic"; empty
  // otherwise): the cell layer thicknesses it used (num_layers x num_cells,
  // from the last pass's eta_depth_m), its pressure q ((num_layers + 1) x
  // num_cells, m^2/s^2) and corrected velocity u^{n+1} (num_layers x
  // num_edges, m/s); per layer k and cell i (index k * num_cells + i) the
  // foot of the vertical velocity's characteristic from the centroid and
  // the cell it fell in (-1: outside omega, w = 0 there).
  // With flow.semi_lagrangian = "maccormack" also the round trip's forward
  // foot from the centroid and its cell (-1: the cell kept the sampled
  // value) and the sampled values w^ before the correction (num_layers x
  // num_cells, m/s).
  struct NonHydrostatic {
    Eigen::MatrixXd dz_cell_m, q_m2_s2, u_m_s;
    std::vector<Eigen::Vector2d> foot_m;
    std::vector<int> foot_cell;
    std::vector<Eigen::Vector2d> forward_foot_m;
    std::vector<int> forward_foot_cell;
    Eigen::MatrixXd w_hat_m_s;
  };
  NonHydrostatic nonhydrostatic;
};

}  // namespace rowflow
