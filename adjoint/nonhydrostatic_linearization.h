// Tangent-linear and adjoint of the correction step (paper eq. 10;
// flow/nonhydrostatic_correction.h) as HydrostaticStep::Advance runs it
// after the elevation solve, with flow.nonhydrostatic_hull = "split"
// (q_N = 0 on the whole surface). Its inputs: the hydrostatic step's
// velocity u~, the state's u^n and w^n (through the vertical velocity's
// semi-Lagrangian predictor) and the surface eta_depth of the last pass
// (through the layer thicknesses); its outputs: u^{n+1}, w^{n+1} (from
// continuity with u^{n+1}) and the change of eta^{n+1} (and of the head).
//
// With x = (u, wbar), the constraints C(dz_e) x = 0 and the pressure's
// velocity G(dz_c) q, the step is x^{n+1} = x~ + G q with
// C (x~ + G q) = 0, so
//   S dq = -(C dx~ + dC x^{n+1} + C dG q) / dt,  S = C G / dt,
//   du^{n+1} = du~ + G_u dq,
// S the forward step's SPD pressure matrix: the adjoint solves with it
// too. Frozen at the forward step's choices: the cells the predictor's
// feet fell in, the dry layers, the layer holding the surface.
//
// Ownership: keeps references to the step, the state and the trace given
// to Linearize; owns a correction object for S (its pattern, kept factor).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "solver/flow/hydrostatic_step.h"
#include "solver/mesh/cell_field_sampler.h"

namespace rowflow::adjoint {

class NonHydrostaticLinearization {
 public:
  // Throws std::invalid_argument unless the step runs the correction with
  // the splitting under the hull.
  explicit NonHydrostaticLinearization(const HydrostaticStep& step);
  ~NonHydrostaticLinearization();

  // Perturbations or adjoints of what the correction reads.
  struct Inputs {
    Eigen::MatrixXd u_tilde_m_s;   // num_layers x num_edges: the hydrostatic u^{n+1}
    Eigen::MatrixXd u_before_m_s;  // num_layers x num_edges: u^n
    Eigen::MatrixXd w_before_m_s;  // num_layers x num_cells: w^n on the layer tops
    Eigen::VectorXd eta_depth_m;   // per cell: the last pass's eta_depth
  };
  // ... and of what it writes.
  struct Outputs {
    Eigen::MatrixXd u_m_s;         // u^{n+1}
    Eigen::MatrixXd w_m_s;         // w^{n+1}
    Eigen::VectorXd eta_change_m;  // added to eta^{n+1} and to the head
  };

  // At the correction of the step from `before` that filled `trace`
  // (trace.nonhydrostatic). False, with *message, when the trace lacks it.
  bool Linearize(double dt_s, const FlowState& before, const FlowStepTrace& trace, std::string* message);
  void Tangent(const Inputs& d, Outputs* out) const;
  // bar(inputs) = J^T bar(outputs) (overwritten).
  void Adjoint(const Outputs& bar, Inputs* bar_in) const;
  // Conjugate-gradient iterations of the tangent and adjoint solves so far.
  int solve_iterations() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rowflow::adjoint
