// Semi-Lagrangian treatment of the material derivative (paper eq. 7): for
// every edge midpoint x and layer, trace the characteristic back over dt
// with the frame-relative velocity at t^n (Euler sub-steps), and return the
// normal component there, u^n(X^n) . n_j. Foot points that leave omega
// through an open boundary take the exterior state u_ext; through a wall
// they stop at the wall.
//
// The velocity at foot points is P1 interpolation of area-averaged nodal
// vectors. That interpolation smooths the field a little at every step,
// even at zero displacement. The smoothing keeps the step stable with the
// explicit transport of eta by a strong mean flow (interpolants exact at
// the edge midpoints, P2 Lagrange or the RT0 field itself, were tried and
// grow without bound in the boat-fixed frame's stream), at the price of
// slowing the transport of short waves by that stream.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "solver/flow/flow_step_trace.h"
#include "solver/flow/velocity_reconstruction.h"
#include "solver/mesh/point_locator.h"

namespace rowflow {

class SemiLagrangian {
 public:
  // defect_weight r in [0, 1]: the value at the foot is
  // v(X) . n_j + r (u_j - v(x_j) . n_j), v the P1 interpolant. r = 0 is the
  // smoothing form; r = 1 the incremental form, exact at zero displacement
  // (the interpolant's smoothing cancels there), whose symbol for a uniform
  // stream S e^{-i k U dt} + (1 - S) (S in [0, 1] the smoothing's) keeps
  // |G| <= 1; r < 1 removes the fraction 1 - r of the interpolation defect
  // each step, which damps the modes the interpolant does not see (grid
  // scale) at 1 - r per step and resolved waves at (1 - r) times the
  // smoothing form's rate (flow_options.h).
  SemiLagrangian(const Mesh& mesh, const PointLocator& locator,
                 const VelocityReconstruction& reconstruction, double courant, int max_substeps,
                 double defect_weight = 0.0, bool maccormack = false);

  // maccormack: the value at the foot u^ (the smoothing form above) is
  // corrected by half the round trip's error (Selle et al., J. Sci. Comput.
  // 35, 2008): u~ is u^'s P1 interpolant at the end of the characteristic
  // traced forward from the midpoint over dt in the same field u^n, and the
  // result is u^ + (u_j - u~) / 2. With S the interpolant's smoothing
  // symbol at rest, S becomes S + (1 - S^2) / 2 = 1 - (1 - S)^2 / 2: the
  // damping falls from order (k h)^2 to (k h)^4. It is linear in the field
  // and exact for constants. No limiter. Where either trace leaves omega
  // (an open boundary or a wall), or the forward trace ends in a cell with
  // a node on an open boundary, the edge keeps u^: there u^'s interpolant
  // mixes in the exterior state, and the round trip's "error" would be the
  // jump to it (corrected, it grew 1.07 per step at an inflow boundary at
  // stream Courant 0.4, adjoint/stream_stability.h).

  // Whether a node of `cell` lies on an open boundary (maccormack keeps the
  // sampled value where its forward trace ends in such a cell).
  bool TouchesOpenBoundary(int cell) const { return touches_open_[cell] != 0; }

  // u: num_layers x num_edges at t^n; exterior_velocity: frame-relative
  // velocity of undisturbed water (m/s). Output fu has the shape of u; it is
  // zero on walls and traced from the midpoint on open boundary edges.
  // cell_vectors (per layer, per cell) are returned for reuse (friction,
  // viscosity). trace (optional) receives the characteristics' paths.
  void Advect(const Eigen::MatrixXd& u, const Eigen::Vector2d& exterior_velocity_m_s,
              double dt_s, Eigen::MatrixXd* fu,
              std::vector<std::vector<Eigen::Vector2d>>* cell_vectors,
              CharacteristicTrace* trace = nullptr) const;

 private:
  // The round trip's correction of one layer (maccormack): uk the layer's
  // u^n, nodal_u its nodal vectors, interior the edges whose backward trace
  // ended inside omega; fuk holds u^ and receives the corrected values;
  // trace (optional) receives the forward paths of that layer.
  void CorrectRoundTrip(const Eigen::VectorXd& uk, const std::vector<Eigen::Vector2d>& nodal_u,
                        const std::vector<char>& interior, double dt,
                        Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> fuk, int layer,
                        CharacteristicTrace* trace) const;

  const Mesh& mesh_;
  const PointLocator& locator_;
  const VelocityReconstruction& reconstruction_;
  double courant_;
  int max_substeps_;
  double defect_weight_;
  bool maccormack_;
  std::vector<double> edge_scale_m_;  // per edge: shortest edge of the adjacent cells
  std::vector<char> touches_open_;    // per cell: a node on an open boundary
};

}  // namespace rowflow
