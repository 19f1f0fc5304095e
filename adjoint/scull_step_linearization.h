// Tangent-linear and adjoint of one step of the coupled scull
// (model/scull_model.h, flow mode, dynamics.coupling = "implicit") with
// respect to the state it advances: ScullState's differentiable part
// (ScullStateVector). The step is differentiated as the forward model runs
// it (ScullModel::Step, which fills a ScullStepTrace):
//  1. the explicit wrench at t^n: the oars' world wrench turns with the pitch
//     phi^n, air drag with v^{n-1/2}, the known flow part moves its moment
//     to O = (S_x, S_z)^n;
//  2. the predictor q0 (body/planar_body.h Newton, friction implicit):
//     implicit function theorem on its momentum residual; it reaches the
//     converged step only through the boat-fixed frame's velocity
//     V^{n+1} = (q0_x - S_x^n) / dt;
//  3. the coupled solve of (H, q^{n+1}) converged (contact/body_coupling.h):
//     the flow step's linearization with the body block
//     (adjoint/flow_step_linearization.h), the body's equations at q^{n+1}
//     (momentum residual with friction, exact partials by ceres::Jet), Psi
//     and the pressure's arms at q^{n+1} (adjoint/hull_coupling_linearization.h);
//  4. the flow wrench and wetted area at t^{n+1} (hull/hull_forces.h) from
//     H^{n+1} and the samples at q^{n+1}.
// The crew's kinematics, oar forces, masses and the constants of the static
// equilibrium enter through the same residuals: their parameter
// derivatives (adjoint/crew_linearization.h) when a CrewLinearization is
// given (prescribed oar model).
// Dynamic oars (oars.model = "dynamic"): the crew's drive
// state joins the state (ScullStateVector::crew_drive). The segments at
// t^{n+1} and the oars' force of the step respond to q^{n+1} through the
// pins' speed U^{n+1/2}, so the body's Jacobian takes the response
// (adjoint/crew_drive_linearization.h) and the drive's state at t^{n+1}
// follows from z^n and U. Of their parameters the target power is
// differentiated (oar_force_scale below); the crew's and the stroke rate
// are not yet. In the flow mode the predictor's residual takes the drive's
// response at the predicted pose, the coupled solve's at q^{n+1}.
//
// Ownership: keeps references to the model and to what Linearize is given.
#pragma once

#include <Eigen/Core>
#include <memory>

#include "adjoint/flow_step_linearization.h"
#include "solver/model/scull_model.h"

namespace rowflow::adjoint {

// A perturbation (tangent) or adjoint of ScullState's differentiable part.
struct ScullStateVector {
  Eigen::Vector3d q_old = Eigen::Vector3d::Zero(), q = Eigen::Vector3d::Zero();  // m, m, rad
  // (F_x, F_z, moment about the reference point of that level): N, N, N m.
  Eigen::Vector3d flow_wrench = Eigen::Vector3d::Zero(), flow_wrench_old = Eigen::Vector3d::Zero();
  double wetted_area_m2 = 0.0;
  double frame_velocity_m_s = 0.0;
  Eigen::MatrixXd u_m_s;          // num_layers x num_edges
  Eigen::VectorXd head_m, eta_m;  // per cell
  // flow.pressure = "nonhydrostatic" only (prognostic there): w on the
  // layer tops, num_layers x num_cells; empty otherwise.
  Eigen::MatrixXd w_m_s;
  // oars.model = "dynamic" only: the crew's drive state
  // (adjoint/crew_drive_linearization.h's z); empty otherwise, and empty
  // counts as zero.
  Eigen::VectorXd crew_drive;
  double Dot(const ScullStateVector& o) const;
  // *this += a x, for x shaped like *this (x's empty parts count as zero).
  void Axpy(double a, const ScullStateVector& x);
};

// Perturbations (tangent) or adjoints of the step's differentiable
// constants: the Chezy coefficient, the friction line's constants, and a
// relative scale of the oar forces (prescribed oars: every oar force is
// proportional to the peak handle force, itself to oars.target_power_W when
// that is set, so d(oar forces) = oar_force_scale (oar forces); dynamic
// oars: the relative change of oars.target_power_W, which sets the force
// scales at the catches).
// crew: the crew parameters (adjoint/crew_linearization.h), indexed as
// CrewParameterNames(model); empty means zero.
struct ScullParameterVector {
  double chezy_m05_s = 0.0, ittc_a = 0.0, ittc_b = 0.0, form_factor_k = 0.0;
  double oar_force_scale = 0.0;
  Eigen::VectorXd crew;
};

class CrewLinearization;

class ScullStepLinearization {
 public:
  // crew (optional, not owned, outlives this): the crew parameters'
  // derivatives, for those it carries; null: the crew is data.
  explicit ScullStepLinearization(const ScullModel& model, const CrewLinearization* crew = nullptr);
  ~ScullStepLinearization();

  // At the step `before` -> `after` that filled `trace`.
  FlowLinearizationSummary Linearize(const ScullState& before, const ScullState& after,
                                     const ScullStepTrace& trace);
  ScullStateVector Zero() const;
  void Tangent(const ScullStateVector& d_before, const ScullParameterVector& d_parameters,
               ScullStateVector* d_after) const;
  // bar(before) = J_x^T bar(after) (overwritten); bar_parameters += J_p^T
  // bar(after).
  void Adjoint(const ScullStateVector& bar_after, ScullStateVector* bar_before,
               ScullParameterVector* bar_parameters) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rowflow::adjoint
