// The correction step of the paper's section 2.1, eq. (10): after the
// hydrostatic step has given the intermediate velocity u~ and eta^{n+1},
// the hydrodynamic pressure q projects (u~, w~) onto velocities that satisfy
// the discrete continuity equation, with q = 0 on the free surface.
//
// Vertical treatment (compact, in the manner of Stelling & Zijlema 2003):
// q lives on the layer interfaces p = 0..N (p = 0 the bottom, p = N the
// surface); the horizontal pressure gradient of layer k is that of the
// interface mean Q_k = (q_k + q_{k+1}) / 2, and the vertical momentum
// equation holds for the layer-mean vertical velocity
// wbar_k = (w_k + w_{k+1}) / 2 (w_p on interface p, w_0 = 0):
//
//   u_kj^{n+1}    = u~_kj    - dt (Q_k,r - Q_k,l) / delta_j        (edges)
//   wbar_ki^{n+1} = wbar~_ki - dt (q_k+1,i - q_k,i) / dz_ki        (cells)
//
// and the constraint of interface p is the mean of the continuity
// equations of the layers below and above it,
//
//   c_p = (D_p-1 + D_p) / 2 + A_i (wbar_p - wbar_p-1) = 0,
//   D_k = sum_j s_ij l_j dz_kj u_kj      (D_-1 = D_N = 0, wbar_-1 = 0),
//
// which, from w_0 = 0, is equivalent to every layer's continuity equation.
// Written so, the projection is the least change of kinetic energy
// (weights l_j delta_j dz_kj and A_i dz_ki) under the constraints, and the
// pressure equation S q = -c(u~, wbar~) / dt has the symmetric positive
// definite S = B M^-1 B^T (B: the constraints, M: the weights). Its linear
// dispersion with N layers, semi-discrete in the vertical
// (flow/layer_dispersion.h): phase speed within 4.6 % (N = 1, k h <= pi),
// 0.71 % (N = 2), 0.31 % (N = 3) of omega^2 = g k tanh(k h) for k h <= 5.
//
// The hull (section 2.3), flow.nonhydrostatic_hull: "split" (the paper's
// splitting, the constraint in the hydrostatic step only) has q_N = 0 on
// the whole surface, and the caller passes no contact cells. "rigid_lid":
// where the hydrostatic step pressed the surface against the hull
// (lambda > 0), the surface stays at Psi, q_N becomes an unknown (the
// correction's share of the hull pressure, which is then lambda + q_N), and
// its constraint c_N = D_N-1 / 2 + A (w_top - wbar_N-1) with
// w_top = -sum_k D_k(u~) / A keeps the column's net inflow, hence eta,
// unchanged. Elsewhere q_N = 0.
//
// Open boundaries take q = 0 outside (the undisturbed exterior is
// hydrostatic): their edges are corrected with Q_r = 0 over the distance
// from the circumcentre to the edge, as the free surface takes q_N = 0;
// walls keep u = 0 (no correction, a Neumann condition on q).
//
// After the projection, eta^{n+1} takes the corrected fluxes with the
// hydrostatic step's theta weighting (volume conserved exactly), and w on
// the interfaces follows from continuity with u^{n+1}, bottom up.
// The predictor wbar~ is wbar^n at the foot of the characteristic through
// the cell centroid (eq. 7's semi-Lagrangian treatment, one Euler step
// with the layer's cell velocity); vertical viscosity acts on u only.
//
// Ownership: holds the pattern of S, the kept factorization that
// preconditions the conjugate-gradient solve, and the previous step's q
// (the solve's start). The unknowns are q_0..q_N-1 of every cell and q_N of
// the cells the hull can touch (a free one's an identity row): the pattern,
// and its symbolic analysis, change only when that set does (never in the
// boat-fixed frame). The caller owns the velocities.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <string>
#include <vector>

#include "solver/flow/flow_options.h"
#include "solver/mesh/mesh.h"

namespace rowflow {

// What one correction did: the solve's cost and how well the constraints
// hold after it.
struct NonHydrostaticSummary {
  int cg_iterations = 0;        // preconditioned conjugate-gradient iterations
  int factorizations = 0;       // numeric factorizations of S in this step
  double relative_residual = 0.0;  // |S q - b| / |b| at exit
  // Largest |c_p| / A_i after the correction, m/s (the continuity defect
  // as a vertical velocity).
  double max_continuity_defect_m_s = 0.0;
  int contact_cells = 0;  // cells whose q_N is an unknown
  // Largest rise of eta the correction made in a cell the hull presses
  // (lambda > 0), m: zero with the rigid lid, the splitting's defect
  // otherwise (filled by HydrostaticStep).
  double max_hull_surface_rise_m = 0.0;
  // Volume the corrected open-boundary fluxes carry out of omega in addition
  // to the hydrostatic step's, with its theta weighting, m^3.
  double boundary_outflow_m3 = 0.0;
  std::string message;    // why Apply failed
};

class NonHydrostaticCorrection {
 public:
  // area_m2: cell areas (not owned; must outlive this object).
  NonHydrostaticCorrection(const Mesh& mesh, const FlowOptions& options, const Eigen::VectorXd& area_m2);
  ~NonHydrostaticCorrection();

  struct Input {
    double dt_s = 0.0;
    // Layer thicknesses (num_layers x num_edges, num_layers x num_cells), m:
    // the edges' are the hydrostatic step's flux areas.
    const Eigen::MatrixXd* dz_edge_m = nullptr;
    const Eigen::MatrixXd* dz_cell_m = nullptr;
    // Per cell: the hydrostatic step pressed the surface against the hull.
    const std::vector<char>* contact = nullptr;
    // The cells the hull can touch (HullSamples::cells, ascending; null: no
    // hull). Every contact cell must be one: they carry the q_N unknowns.
    const std::vector<int>* hull_cells = nullptr;
    double theta = 0.5;  // the hydrostatic step's implicitness (for eta)
  };

  // u: on entry u~ (num_layers x num_edges), on exit u^{n+1} (interior
  // and open boundary edges corrected; walls keep theirs). wbar: on entry wbar~
  // (num_layers x num_cells), on exit wbar^{n+1}. q: out, (num_layers + 1) x
  // num_cells, m^2/s^2. eta_change: out, per cell, the change of eta^{n+1}
  // the corrected fluxes make, m. w_interface (optional): out,
  // InterfaceVerticalVelocity of u^{n+1}. Returns false (outputs
  // unspecified) when the solve does not converge; summary->message says why.
  bool Apply(const Input& in, Eigen::MatrixXd* u, Eigen::MatrixXd* wbar, Eigen::MatrixXd* q,
             Eigen::VectorXd* eta_change, NonHydrostaticSummary* summary,
             Eigen::MatrixXd* w_interface = nullptr);

  // Constraint residuals c_p,i (as in the header comment; (num_layers + 1) x
  // num_cells, m^3/s) of velocities u, wbar with w_top the columns' target
  // surface velocity (used in contact cells only).
  Eigen::MatrixXd ConstraintResidual(const Input& in, const Eigen::MatrixXd& u, const Eigen::MatrixXd& wbar,
                                     const Eigen::VectorXd& w_top_m_s) const;
  // Vertical velocity on the interfaces 1..N (num_layers x num_cells: the
  // top of each layer) from continuity with u, bottom (w = 0) up.
  Eigen::MatrixXd InterfaceVerticalVelocity(const Input& in, const Eigen::MatrixXd& u) const;

  // The step's linear pieces, for its tangent and adjoint
  // (adjoint/nonhydrostatic_linearization.h), with the free surface's
  // q_N = 0 in every cell (the splitting's). dz_edge as Input::dz_edge_m.
  //
  // Layer divergence D_k,i = sum_j s_ij l_j dz_kj u_kj (num_layers x
  // num_cells, m^3/s), and for an adjoint d_bar the per-edge factor
  // g_kj = l_j sum_i s_ij d_bar_k,i of both its derivatives
  // (u_bar = dz o g, dz_bar = u o g).
  Eigen::MatrixXd LayerDivergence(const Eigen::MatrixXd& dz_edge, const Eigen::MatrixXd& u) const;
  Eigen::MatrixXd LayerDivergenceTranspose(const Eigen::MatrixXd& d_bar) const;
  // The constraints c_p (p < N) of a divergence D and layer-mean w, and the
  // transpose: d_bar, wbar_bar from c_bar (its row N ignored).
  Eigen::MatrixXd Residual(const Eigen::MatrixXd& d, const Eigen::MatrixXd& wbar) const;
  void ResidualTranspose(const Eigen::MatrixXd& c_bar, Eigen::MatrixXd* d_bar,
                         Eigen::MatrixXd* wbar_bar) const;
  // The projection's change of u for a pressure q ((N + 1) x num_cells):
  // -dt (Q_r - Q_l) / delta on interior edges, dt Q_l / delta on corrected
  // open boundaries, 0 on dry layers and walls; and its transpose.
  Eigen::MatrixXd PressureVelocity(const Eigen::MatrixXd& dz_edge, double dt, const Eigen::MatrixXd& q) const;
  Eigen::MatrixXd PressureVelocityTranspose(const Eigen::MatrixXd& dz_edge, double dt,
                                            const Eigen::MatrixXd& du_bar) const;
  // InterfaceVerticalVelocity from a divergence, and its transpose (d_bar
  // from w_bar).
  Eigen::MatrixXd VerticalVelocityOf(const Eigen::MatrixXd& d) const;
  Eigen::MatrixXd VerticalVelocityTranspose(const Eigen::MatrixXd& w_bar) const;
  // Solves S q = -c / dt with S assembled for `in` (c: (N + 1) x num_cells,
  // the rows of inactive unknowns ignored; q: out, zero there), by the
  // same preconditioned conjugate gradients and kept factor as Apply,
  // started from `guess` (null: zero). Returns false when it does not
  // converge (summary->message).
  bool SolvePressure(const Input& in, const Eigen::MatrixXd& c, const Eigen::MatrixXd* guess,
                     Eigen::MatrixXd* q, NonHydrostaticSummary* summary);

  // S of the last Apply, full symmetric storage (for tests).
  const Eigen::SparseMatrix<double>& matrix() const { return s_; }
  // Index of q_p of a cell among S's unknowns; -1 for a q_N that is not one.
  int Unknown(int p, int cell) const {
    return p < num_layers_ ? cell * num_layers_ + p : top_unknown_[cell];
  }
  // Symbolic analyses of S's pattern so far.
  int pattern_analyses() const { return pattern_analyses_; }

 private:
  struct Factor;
  // Builds S's pattern, its entry positions and symbolic analysis for the
  // hull cells `hull_cells`.
  void BuildPattern(const std::vector<int>& hull_cells);
  // Layer divergence D_k,i of u (num_layers x num_cells), m^3/s.
  Eigen::MatrixXd LayerDivergence(const Input& in, const Eigen::MatrixXd& u) const {
    return LayerDivergence(*in.dz_edge_m, u);
  }
  // ConstraintResidual from a layer divergence.
  Eigen::MatrixXd ResidualOf(const Eigen::MatrixXd& d, const Eigen::MatrixXd& wbar,
                             const Eigen::VectorXd& w_top) const;
  // Checks `in` and brings S's pattern and values to it.
  bool Prepare(const Input& in, NonHydrostaticSummary* summary);
  void Assemble(const Input& in);

  const Mesh& mesh_;
  FlowOptions options_;
  const Eigen::VectorXd& area_;
  int num_layers_;
  Eigen::SparseMatrix<double> s_;  // column-major, full symmetric storage
  // Positions in s_.valuePtr(): per interior edge j and layer k the 4 x 4
  // block of unknowns (k,l), (k+1,l), (k,r), (k+1,r); per cell i and layer k
  // the 2 x 2 block of (k,i), (k+1,i); per unknown its diagonal.
  // -1 where an unknown does not exist.
  std::vector<std::array<int, 16>> edge_entries_;  // index j * num_layers + k
  std::vector<std::array<int, 4>> cell_entries_;   // index i * num_layers + k
  std::vector<int> diagonal_entries_;
  std::vector<int> top_unknown_;  // per cell: index of q_N, or -1
  std::vector<int> hull_cells_;   // the set the pattern was built for
  int pattern_analyses_ = 0;
  std::unique_ptr<Factor> factor_;
  bool factor_valid_ = false;
  int last_iterations_ = 0;
  std::vector<char> factor_contact_;  // the contact set of the kept factor
  Eigen::MatrixXd q_guess_;  // the previous step's q, (N + 1) x num_cells
};

}  // namespace rowflow
