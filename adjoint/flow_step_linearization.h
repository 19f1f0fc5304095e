// Tangent-linear and adjoint of one hydrostatic step (flow/hydrostatic_step.h)
// at the solution the forward model computed, for a given hull: the
// derivative of (u, H, eta)^{n+1} with respect to (u, H, eta)^n, the Psi
// samples of the hull at t^{n+1}, the frame velocities V^n, V^{n+1} and the
// Chezy coefficient. Everything discrete is frozen at the forward step's
// choices (flow/flow_step_trace.h): the back-tracking sub-steps and the
// cells the characteristics crossed (the foot points still move with the
// velocity: their derivative is the P1 velocity's gradient in the cell), the
// wet layers, the boundary regimes, and the contact status of every Psi
// sample (the constraint's converged solution differentiated with the
// active set frozen). With flow.semi_lagrangian = "maccormack" the round
// trip's forward characteristics are frozen the same way (their sub-steps,
// their cells, and which edges and cells were corrected); their end points
// still move with the velocity.
//
// Per pass of the elevation solve the converged head solves
//   W(H; Psi) + T(eta*, u^n) H = b(eta^n, eta*, u^n, H^n, V, C),
// W piecewise linear, so with the active set frozen
//   K dH = db - dT H - (A_i / Q) sum_{pressed q} dPsi_q,
//   K = T + diag(A_i n_free,i / Q),
// the Newton matrix of the last active-set iteration. K is symmetric: the
// adjoint solves with the same factor. Samples with H_i = Psi_q to within
// degenerate_tolerance_m (lambda = 0 and eta = Psi at once: the derivative
// is one-sided there) are counted in the summary; the forward model's
// convention (free iff Psi_q > H_i) is differentiated.
//
// With the floating body solved with the elevation (contact/body_coupling.h,
// converged), the unknowns are (H, q^{n+1}) and the frozen system is
//   [K  C] [dH]   [db - dT H - (A/Q) sum_pressed dPsi_ext            ]
//   [E  D] [dq] = [body_rhs - ps sum_pressed (A/Q) arm_q dPsi_ext,q   ]
// with C_ia = (A_i/Q) sum_pressed S_qa (S = dPsi/dq), E_ai = -ps (A_i/Q)
// sum_pressed arm_qa, D = R_q + ps sum_pressed (A_i/Q) [arm_q S_q^T -
// (H_i - Psi_q) d arm_q/dq] (R_q: the body's equations without the hull
// pressure, ps: BodyCoupling::pressure_scale); solved through the m x m
// Schur complement D - E K^-1 C (m solves with K's factor at Linearize, m
// more for the adjoint's transpose). body_rhs carries whatever moves the
// body's equations from outside the flow step (the caller differentiates
// them); Psi then moves with the body by S dq, plus any dPsi_ext given.
//
// With flow.pressure = "nonhydrostatic" (nonhydrostatic_hull = "split")
// the correction step follows (adjoint/nonhydrostatic_linearization.h):
// w^n becomes an input and w^{n+1} an output, and the correction's change
// of eta is added to eta^{n+1} and to the head.
//
// Not differentiated here: the time step (a fixed input). The body
// coupling needs surface_iterations = 1.
//
// Ownership: keeps references to the step, the state at t^n, the hull and
// the trace given to Linearize (they must outlive its use); owns the
// factorizations of K (pattern analysed once).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "solver/flow/hydrostatic_step.h"

namespace rowflow::adjoint {

// Perturbations (tangent) or adjoint variables of the step's inputs.
struct FlowStepInputs {
  Eigen::MatrixXd u_m_s;          // num_layers x num_edges, at t^n
  Eigen::VectorXd head_m, eta_m;  // per cell, at t^n
  Eigen::VectorXd psi_m;          // per Psi sample of the hull at t^{n+1}
  Eigen::Vector2d frame_velocity_old_m_s = Eigen::Vector2d::Zero();  // V^n
  Eigen::Vector2d frame_velocity_new_m_s = Eigen::Vector2d::Zero();  // V^{n+1}
  double chezy_m05_s = 0.0;
  // flow.pressure = "nonhydrostatic" only (empty otherwise): w^n on the
  // layer tops, num_layers x num_cells, m/s (prognostic with the correction).
  Eigen::MatrixXd w_m_s;
  // Coupled body only: right side of its linearized equations (m values,
  // the units of its residual rows: kg m, kg m^2).
  Eigen::VectorXd body_rhs;
};

// ... and of its outputs, at t^{n+1}.
struct FlowStepOutputs {
  Eigen::MatrixXd u_m_s;
  Eigen::VectorXd head_m, eta_m;
  Eigen::MatrixXd w_m_s;      // nonhydrostatic only: w^{n+1} (as FlowStepInputs::w_m_s)
  Eigen::VectorXd body_dofs;  // coupled body only: its free DOFs at t^{n+1} (m, rad)
};

// The body's side of the coupled solve at its converged solution q^{n+1}
// (samples in HullSamples order, m free degrees of freedom).
struct CoupledBodyBlock {
  int num_dofs = 0;
  Eigen::MatrixXd psi_sensitivity;       // samples x m: dPsi_q / dq_a
  Eigen::MatrixXd force_arm;             // samples x m (contact/body_coupling.h)
  Eigen::MatrixXd force_arm_derivative;  // samples x m^2: d arm_qa / dq_b at column a m + b
  Eigen::MatrixXd residual_jacobian;     // m x m: R_q
  double pressure_scale = 0.0;           // ps
};

struct FlowLinearizationOptions {
  // |H_i - Psi_q| below this (m) counts a sample as degenerate.
  double degenerate_tolerance_m = 1e-10;
  bool IsValid(std::string* error) const;
};

struct FlowLinearizationSummary {
  bool ok = false;
  std::string message;        // why Linearize refused
  int degenerate_samples = 0; // summed over the passes
  int factorizations = 0;      // of the Newton matrix, one per pass ...
  int borrowed_factors = 0;    // ... unless the forward solver's kept one is of it
};

class FlowStepLinearization {
 public:
  explicit FlowStepLinearization(const HydrostaticStep& step,
                                 const FlowLinearizationOptions& options = {});
  ~FlowStepLinearization();

  // The step the forward model took from `before` (state at t^n) with
  // `hull_new` (may be null), `frame`, `dt_s`, which filled `trace`.
  // hull_new: the samples at t^{n+1} (with a body: at its converged pose);
  // body (optional, kept by reference): the coupled body's block.
  FlowLinearizationSummary Linearize(double dt_s, const FlowState& before,
                                     const HullSamples* hull_new, const FrameMotion& frame,
                                     const FlowStepTrace& trace,
                                     const CoupledBodyBlock* body = nullptr);

  // Zero-valued inputs / outputs of the right shapes.
  FlowStepInputs ZeroInputs() const;
  FlowStepOutputs ZeroOutputs() const;
  // d(outputs) for d(inputs).
  void Tangent(const FlowStepInputs& d_in, FlowStepOutputs* d_out) const;
  // The adjoint: bar(inputs) = J^T bar(outputs) (overwritten).
  void Adjoint(const FlowStepOutputs& bar_out, FlowStepInputs* bar_in) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rowflow::adjoint
