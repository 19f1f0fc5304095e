// One time step of the hydrostatic free-surface model with the hull
// constraint (paper eq. 9 with q = 0, eqs. 11-14, section 2.4), in the
// semi-implicit z-layer form of Casulli & Walters (2000) on the
// orthogonal dual of the triangulation:
//
//  per edge j, layers k:  A_j U_j^{n+1} = G_j - g theta dt / delta_j
//                                         (H_r - H_l)^{n+1} dZ_j
//  per cell i:            W_i(H^{n+1}) = A_i eta_i^n - dt sum_j s_ij L_j
//                                        dZ_j . (theta U^{n+1} + (1-theta) U^n)_j
//
// A_j: tridiagonal (layer thickness, implicit vertical viscosity, Chezy
// friction in the bottom layer, sponge); G_j: semi-Lagrangian term (eq. 7),
// explicit horizontal viscosity, frame inertial force and the explicit part
// of the surface gradient. Eliminating U gives the constrained elevation
// problem solved by ConstrainedElevationSolver. Open boundaries take the
// Flather condition u_n - u_ext.n = sqrt(g / h) (H - eta_ext), implicit in H;
// walls have u_n = 0.
//
// Ownership: holds mesh-dependent precomputation, work arrays and the
// factorization; the caller owns the FlowState and the hull samples.
//
// Open boundaries follow the exterior flow's normal Froude number
// (characteristic speeds u_ext.n +- c, c = sqrt(g h), outward normal):
//   u_ext.n < c      Flather, implicit. Exact for one incoming
//                    characteristic; at supercritical inflow (both incoming)
//                    it still holds the undisturbed state, since nothing
//                    from inside reaches an upstream boundary;
//   u_ext.n >= c     supercritical outflow: nothing imposed, u_n carried out
//                    by the semi-Lagrangian step (both outgoing).
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <vector>

#include "solver/contact/constrained_elevation_solver.h"
#include "solver/flow/flow_options.h"
#include "solver/flow/flow_state.h"
#include "solver/flow/flow_step_trace.h"
#include "solver/flow/nonhydrostatic_correction.h"
#include "solver/flow/semi_lagrangian.h"
#include "solver/flow/velocity_reconstruction.h"
#include "solver/mesh/cell_field_sampler.h"
#include "solver/mesh/point_locator.h"

namespace rowflow {

// Motion of the computational frame (paper section 4.4): axes fixed,
// translating horizontally with velocity V(t) relative to the still water and
// the bottom. Zero in the inertial frame.
struct FrameMotion {
  Eigen::Vector2d velocity_old_m_s = Eigen::Vector2d::Zero();  // V(t^n)
  Eigen::Vector2d velocity_new_m_s = Eigen::Vector2d::Zero();  // V(t^{n+1})
};

struct StepDiagnostics {
  ContactStepSummary contact;
  // Volume that left omega through open boundaries during the step, m^3
  // (including what the sponge layer removed).
  double boundary_outflow_m3 = 0.0;
  // Largest |u| dt / dx over edges and layers.
  double max_courant = 0.0;
  // The correction step's solve (flow.pressure = "nonhydrostatic" only).
  NonHydrostaticSummary nonhydrostatic;
  std::string message;  // why Advance failed
};

class HydrostaticStep {
 public:
  HydrostaticStep(const Mesh& mesh, const FlowOptions& flow, const ContactSolverOptions& contact);

  // Still water at level `level_m` under the hull samples (may be null), with
  // the frame moving at frame_velocity (water at rest in the earth frame).
  FlowState MakeRestState(double level_m, const HullSamples* hull,
                          const Eigen::Vector2d& frame_velocity_m_s) const;

  // Advances `state` from t^n to t^n + dt with the hull at t^{n+1}. Returns
  // false (state unchanged) when the constraint solve fails or a water
  // column empties; the reason is in diagnostics->message.
  // head_guess (optional, one value per cell): the constraint solver's
  // starting point instead of H^n, e.g. H^n carried along with a moving hull.
  // body (optional): the floating body's degrees of freedom solved with the
  // elevation (contact/body_coupling.h); hull_new is then the hull at the
  // predicted pose and body->delta returns the correction.
  // trace (optional) receives what the step's linearization needs
  // (flow/flow_step_trace.h).
  bool Advance(double dt_s, const HullSamples* hull_new, const FrameMotion& frame,
               FlowState* state, StepDiagnostics* diagnostics,
               const Eigen::VectorXd* head_guess = nullptr, BodyCoupling* body = nullptr,
               FlowStepTrace* trace = nullptr);

  const Mesh& mesh() const { return mesh_; }
  const FlowOptions& options() const { return options_; }
  const Eigen::VectorXd& cell_area_m2() const { return area_; }
  const PointLocator& locator() const { return locator_; }
  const VelocityReconstruction& reconstruction() const { return reconstruction_; }
  const SemiLagrangian& semi_lagrangian() const { return semi_lagrangian_; }
  // z of the bottom of each layer, m; sponge rates per edge (momentum) and
  // per cell (elevation), 1/s.
  const std::vector<double>& layer_bottom_m() const { return layer_bottom_m_; }
  const std::vector<double>& sponge_rate_per_s() const { return sponge_rate_per_s_; }
  const std::vector<double>& sponge_cell_rate_per_s() const { return sponge_cell_rate_per_s_; }
  // The sponge relaxes the elevation too (the hydrostatic model only).
  bool elevation_sponge() const { return elevation_sponge_; }
  // The horizontal viscosity's vector Laplacian on one layer's edge
  // velocities, lap = L u (1/m^2; rows of boundary edges empty), and the
  // number of explicit sub-steps it takes over dt_s: per sub-step
  // u <- u + (dt_s / substeps) nu_h L u.
  const Eigen::SparseMatrix<double>& viscosity_laplacian() const { return viscosity_laplacian_; }
  int ViscositySubsteps(double dt_s) const;
  enum class OpenRegime { kWall, kFlather, kSupercriticalOutflow };
  // Regime of boundary edge j for the exterior (frame-relative) velocity.
  OpenRegime OpenBoundaryRegime(int j, const Eigen::Vector2d& u_ext) const;
  // Layer thicknesses of an edge whose surface is at eta_edge_m, into dz
  // (num_layers values, metres); and the edge's surface from cell values
  // (the mean of its two cells, or its one cell on the boundary).
  void LayerThickness(double eta_edge_m, double* dz) const;
  double EdgeSurface(const Eigen::VectorXd& eta, int j) const;
  // The layer whose thickness LayerThickness makes follow the surface (the
  // top wet layer of dz when the surface lies inside it), or -1: what the
  // linearizations differentiate the thicknesses through.
  int SurfaceLayer(const double* dz, double surface_m) const;
  ConstrainedElevationSolver& contact_solver() { return *contact_; }
  const ConstrainedElevationSolver& contact_solver() const { return *contact_; }
  // Depth-averaged velocity vector per cell (frame-relative), m/s.
  std::vector<Eigen::Vector2d> DepthAveragedVelocity(const FlowState& state) const;
  // Total water volume in omega, m^3: sum_i A_i (h + eta_i).
  double WaterVolume_m3(const FlowState& state) const;
  // Mechanical energy of the water in omega, J: potential 1/2 rho g sum_i
  // A_i eta_i^2 (about the datum) plus kinetic 1/2 rho sum_j l_j delta_j
  // sum_k dz_kj (u_kj + V . n_j)^2 (the orthogonal C-grid's energy, exact
  // for a uniform stream: sum_j l_j delta_j (n_j . a)^2 = |a|^2 sum_i A_i),
  // with V the frame's velocity, so that the velocity is the earth's.
  double WaterEnergy_J(const FlowState& state, const Eigen::Vector2d& frame_velocity_m_s) const;
  // Rates at which the water's energy leaves through the open boundaries and
  // into the sponge, W, at a state (earth-frame velocities u_e = u + V):
  //   boundary: sum over open edges l_j [rho g (h + eta) eta u_e.n
  //             + (1/2 rho g eta^2 + 1/2 rho (h + eta) (u_e.n)^2) u.n]
  //             (pressure work, and the energy the frame-relative flow u
  //             carries across; the tangential velocity's kinetic energy is
  //             left out, second order for small waves);
  //   sponge:   rho sum_j sigma_j l_j delta_j sum_k dz_k (u_e.n)^2
  //             + rho g sum_i sigma_i A_i eta_i H_i (momentum and elevation
  //             relaxation).
  // Bottom friction and viscosity are not included.
  struct EnergySinks {
    double boundary_W = 0.0, sponge_W = 0.0;
  };
  EnergySinks WaterEnergySinks(const FlowState& state, const Eigen::Vector2d& frame_velocity_m_s) const;

 private:
  // Normal velocity at boundary edge j at t^{n+1}; flather_term is
  // c H_l^{n+1} (used by the Flather regime only).
  double BoundaryVelocity(int j, const Eigen::Vector2d& u_ext, const Eigen::Vector2d& frame_accel,
                          double dt, double flather_term) const;

  const Mesh& mesh_;
  FlowOptions options_;
  PointLocator locator_;
  VelocityReconstruction reconstruction_;
  SemiLagrangian semi_lagrangian_;
  Eigen::VectorXd area_;
  std::vector<double> layer_bottom_m_;   // z of the bottom of each layer
  std::vector<double> sponge_rate_per_s_;       // per edge (momentum)
  std::vector<double> sponge_cell_rate_per_s_;  // per cell (elevation)
  double min_delta_m_ = 0.0;                    // smallest interior edge_delta_m
  Eigen::SparseMatrix<double> viscosity_laplacian_;  // num_edges x num_edges
  DualGraphMatrix wave_operator_;        // T, rebuilt every step
  std::unique_ptr<ConstrainedElevationSolver> contact_;
  // The correction step (eq. 10), when flow.pressure = "nonhydrostatic".
  std::unique_ptr<NonHydrostaticCorrection> nonhydrostatic_;
  // The sponge's elevation relaxation (off with the correction: a volume
  // sink the layer continuity equations do not see, it made the default
  // quad's outflow boundary grow unstable, |eta| x2.2 per second from
  // t = 12 s; the momentum and vertical-velocity relaxation remain).
  bool elevation_sponge_ = true;
  CellFieldSampler cell_sampler_;
  // Work arrays, num_layers x num_edges.
  Eigen::MatrixXd dz_, ainv_dz_, ainv_g_, fu_;
};

}  // namespace rowflow
