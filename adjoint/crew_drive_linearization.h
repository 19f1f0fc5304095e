// The dynamic oars' step (oars.model = "dynamic", body/crew_drive.h, with
// the scull step's bookkeeping CrewDrive::Settle) linearized with respect
// to the crew's drive state and the pins' speed U^{n+1/2}:
//   z^{n+1} = Z(z^n, U, P; p),  dz^{n+1} = A dz^n + b dU + c d(ln P) + P_p dp,
// P the target power (oars.target_power_W; c = 0 without one), which moves
// the force scale at each catch, p the crew parameters (optional).
// z is the differentiable part of CrewDriveState, laid out as
//  - per rower (bow to stern) kRowerValues values: theta (rad); the catch
//    time, the last finish's time (s), the hands' speed then (m/s), the
//    body's extension then (3, [0, 1]); half_old's handle force (N), handle
//    power (W), blade loss (W), propulsive force (N), hands' force (N),
//    blade slip (m/s), drive fraction; the force scale (N), the stroke's
//    handle work (J) and time (s);
//  - the segments' (x, y) in the boat frame at t^{n-1}, then at t^n (m),
//    kNumSegments per rower.
// The events (a catch or a finish inside the step, the fixed-power update
// at a catch) are those of the forward step: the derivative is the exact
// one of the branch it took. Each rower's block is differentiated by
// ceres::Jet through the same CrewDriveT code the forward model runs, the
// implicit midpoint solve by the implicit function theorem.
//
// Ownership: keeps what it needs of the model (the crew, copied).
#pragma once

#include <ceres/jet.h>

#include <Eigen/Core>
#include <memory>

#include "adjoint/crew_linearization.h"
#include "solver/model/scull_model.h"

namespace rowflow::adjoint {

class CrewDriveLinearization {
 public:
  static constexpr int kRowerValues = 17;
  // Offsets inside a rower's block.
  static constexpr int kTheta = 0, kHalfOldPower = 8, kHalfOldPropulsive = 10,
                       kHalfOldHands = 11, kForceScale = 14;

  // Throws std::invalid_argument when the model has no dynamic oars.
  explicit CrewDriveLinearization(const ScullModel& model);
  ~CrewDriveLinearization();
  int size() const { return size_; }
  int num_rowers() const { return rowers_; }
  int num_segments() const { return rowers_ * kNumSegments; }
  // The first index of the segments' positions at t^{n-1} and at t^n.
  int masses_old_offset() const { return rowers_ * kRowerValues; }
  int masses_offset() const { return masses_old_offset() + 2 * num_segments(); }

  // z of a state (values), for tests and differences.
  Eigen::VectorXd Values(const CrewDriveState& s) const;
  // s with z's values put in (the flags and masses' kg kept).
  CrewDriveState WithValues(const CrewDriveState& s, const Eigen::VectorXd& z) const;

  // At the step t_n -> t_n + dt from `before` with the pins' speed U.
  void Linearize(const CrewDriveState& before, double t_n_s, double dt_s, double pin_speed_m_s);
  const Eigen::MatrixXd& state_jacobian() const { return a_; }  // A, size x size
  const Eigen::VectorXd& speed_jacobian() const { return b_; }  // b, size
  const Eigen::VectorXd& power_jacobian() const { return c_; }  // c, size

  // The same step's derivative in the crew parameters (crew_linearization.h)
  // at fixed z^n and U: dz^{n+1}/dp, size x crew.num_parameters() (zero in
  // the parameters crew does not carry).
  void LinearizeParameters(const CrewLinearization& crew, const CrewDriveState& before,
                           double t_n_s, double dt_s, double pin_speed_m_s);
  const Eigen::MatrixXd& parameter_jacobian() const { return p_; }
  // The case's initial drive state's derivative in them, dz^0/dp.
  Eigen::MatrixXd InitialParameterJacobian(const CrewLinearization& crew, double dt_s) const;

 private:
  using Jet = ceres::Jet<double, kRowerValues + 2>;  // a rower's block, U, ln P
  struct JetCrew;
  std::unique_ptr<JetCrew> jet_;
  double target_power_W_ = 0.0;
  int rowers_ = 0, size_ = 0;
  Eigen::MatrixXd a_, p_;
  Eigen::VectorXd b_, c_;
};

}  // namespace rowflow::adjoint
