// The crew when the water decides the drive (oars.model = "dynamic"): the
// oar angle theta of each rower is a state, the body follows the handle,
// and the recovery fills the rest of the cycle at the stroke rate.
//
// Catches fall at fixed times, (k + phase_offset) / stroke rate. Then, per
// rower:
//  - Drive. The rower applies F_h = F_s shape(s) per oar (body/oar.h's
//    force curve; the scale F_s is the state's force_scale_N:
//    oars.peak_handle_force_N, or what the fixed-power mode sets) against
//    the oar's sweep s = (theta - theta_c) / (theta_f - theta_c), as
//    instrumented oarlocks give gate force against gate angle, and the oar
//    turns at
//      dtheta/dt = beta(t - t_catch) * omega_b(theta, U, F_h),
//    omega_b the speed at which the blade balances F_h (body/oar_drive.h)
//    and beta a quintic smooth step from 0 to 1 over oars.catch_time_s: the
//    oar leaves the catch at rest, with C2 angle, and reaches the water's
//    speed with the blade still in the air. The blade then buries over the
//    next catch_time_s, its immersion the same smooth step one
//    catch_time_s later, and meanwhile the handle force is what the partly
//    buried blade holds at that speed (immersion x F_h). A blade that
//    buried while the oar was slower than the water would back water: an
//    elite catch does not. One step integrates it by the implicit midpoint rule with
//    the pins' speed U^{n+1/2} of the step, so theta^{n+1} and everything
//    that follows from it are functions of q^{n+1}, solved with the body
//    (body/planar_body.h, crew_response).
//  - Body. Legs, trunk and arms share the handle's travel xi = (sin theta -
//    sin theta_c) / (sin theta_f - sin theta_c)
//    (StrokeCycle::HandleTravelExtension): the legs alone at the catch, the
//    arms alone at the finish, overlapping in between; the hands sit on
//    the handle, pin + L_i sin(theta).
//  - Finish. The drive ends when theta reaches theta_f, the angle at which
//    the handle is at the body's finish pose (or, if the boat is too slow,
//    after oars.max_drive_fraction of the cycle). The end is smooth: the
//    force curve is zero with two vanishing derivatives there, so the blade
//    leaves at the water's speed with no load; the body's windows end flat;
//    the step that holds the finish splits at the crossing, its loads
//    weighted by the part of the step in the drive.
//  - Recovery (kinematic). The body goes back to the catch on the
//    recovery's windows stretched over what is left of the cycle; the hands
//    follow the body plus v_f T_b H((t - t_f) / T_b), H(s) = s - 6 s^3 +
//    8 s^4 - 3 s^5, which carries the handle's finish speed v_f into the
//    recovery with C2 position and dies out over T_b =
//    oars.recovery_blend_fraction of the recovery; theta follows the hands.
// Parametric stroke cycles only (a measured kinematics file prescribes the
// drive in time).
//
// Written once for any scalar (double; ceres::Jet for the derivatives of a
// step with respect to the rowers' states, the boat speed, the crew's
// parameters and the period): the events (catch, finish, the finish
// split) are decided on the values, and the implicit midpoint solve is
// differentiated by the implicit function theorem at its converged value.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "solver/body/crew.h"
#include "solver/body/oar_drive.h"

namespace rowflow {

// One rower's drive at one time level t^n.
template <typename T>
struct RowerDriveStateT {
  T theta_rad{0.0};
  bool in_drive = false;
  // In the drive: its catch; in the recovery: the next catch (s).
  T catch_time_s{0.0};
  // The last finish: time, the hands' speed relative to the boat then
  // (m/s), and the body's extension (legs, trunk, arms in [0, 1]).
  T finish_time_s{0.0};
  T finish_hands_speed_m_s{0.0};
  Eigen::Matrix<T, 3, 1> finish_extension = Eigen::Matrix<T, 3, 1>::Constant(T(1.0));
  // Loads over the step (t^{n-1}, t^n), averaged over it.
  OarLoadsT<T> half_old;
  // The handle force's scale: peak_handle_force_N, or what the fixed-power
  // mode (oars.target_power_W) last set it to (N per oar).
  T force_scale_N{0.0};
  // Handle work and time since the last catch (J, s; the time from the
  // catch itself, not from its step): what the fixed-power mode measures a
  // stroke by.
  T stroke_work_J{0.0}, stroke_time_s{0.0};
};
using RowerDriveState = RowerDriveStateT<double>;

// The crew's drive state at t^n with the segments at t^{n-1} and t^n.
template <typename T>
struct CrewDriveStateT {
  std::vector<RowerDriveStateT<T>> rowers;
  std::vector<PointMassT<T>> masses_old, masses;  // all segments, boat frame
  // Flattened for checkpoints (model/scull_checkpoint.h), and back;
  // Unpack throws std::invalid_argument when the size does not fit. double
  // only.
  std::vector<double> Pack() const;
  static CrewDriveStateT Unpack(const std::vector<double>& packed, int rowers);
};
using CrewDriveState = CrewDriveStateT<double>;
template <>
std::vector<double> CrewDriveStateT<double>::Pack() const;
template <>
CrewDriveStateT<double> CrewDriveStateT<double>::Unpack(const std::vector<double>& packed,
                                                        int rowers);

// What one step does to the crew: the states and segments at t^{n+1} and
// each rower's loads averaged over the step.
template <typename T>
struct CrewDriveStepT {
  std::vector<RowerDriveStateT<T>> rowers;
  std::vector<PointMassT<T>> masses;
  std::vector<OarLoadsT<T>> loads;
};
using CrewDriveStep = CrewDriveStepT<double>;

template <typename T>
class CrewDriveT {
 public:
  // Keeps a copy of `crew`; the cycle's period is period_s (<= 0: the
  // crew's stroke rate). Throws std::invalid_argument for measured
  // kinematics (the drive would be prescribed in time) or a finish the oar
  // cannot reach (checked for double).
  explicit CrewDriveT(const CrewT<T>& crew, const T& period_s = T(0.0));
  // At t = 0: each rower in the recovery before its first catch (or, with a
  // negative phase offset, in the drive at the kinematic cycle's angle), at
  // rest relative to the boat.
  CrewDriveStateT<T> Initial(double dt_s) const;
  // The crew's segment masses (kg) put into segments laid out as a state's
  // (rower by rower, kNumSegments each), positions kept: a stored state's
  // segments then weigh what this crew's do.
  void ApplyMasses(std::vector<PointMassT<T>>* masses) const;
  // Step t^n -> t^n + dt_s at boat speed U^{n+1/2} (m/s).
  void Advance(const CrewDriveStateT<T>& at_n, const T& t_n_s, const T& dt_s,
               const T& boat_speed_m_s, CrewDriveStepT<T>* out) const;
  // One rower's part of Advance (each rower's step depends only on its own
  // state and the boat speed): its state at t^{n+1}, its loads averaged
  // over the step and its segments appended to *masses.
  void AdvanceRower(int rower, const RowerDriveStateT<T>& at_n, const T& t_n_s, const T& dt_s,
                    const T& boat_speed_m_s, RowerDriveStateT<T>* after, OarLoadsT<T>* loads,
                    std::vector<PointMassT<T>>* masses) const;
  // What the scull's step keeps of one rower's step (model/scull_model.h)
  // t_n -> t_n + dt_s: the loads as the next step's half_old, the stroke's
  // handle work and time, and at a catch the fixed-power update. With
  // target_power_W > 0, at each catch the force scale moves so that the
  // stroke just ended would have had the target mean handle power: within a
  // stroke the oar turns at about the water's speed whatever the force, so
  // P ~ F and the step is the full target / P (a fixed-length run from a
  // stored state holds the target to 0.02-0.5 % from its second stroke;
  // the damped step (target / P)^(1/2) left it 4-7 % off). Strokes shorter
  // than half a period (the run's first) or without work leave the scale.
  void Settle(const RowerDriveStateT<T>& before, const OarLoadsT<T>& loads, const T& t_n_s,
              const T& dt_s, const T& target_power_W, RowerDriveStateT<T>* after) const;
  double catch_angle_rad() const { return theta_catch_; }
  T finish_angle_rad(int rower) const { return theta_finish_[rower]; }
  const T& period_s() const { return period_s_; }
  // The handle's travel xi at an angle, and the oar's sweep (theta -
  // theta_c) / (theta_f - theta_c), both clamped to [0, 1].
  T Progress(int rower, const T& theta_rad) const;
  T SweepProgress(int rower, const T& theta_rad) const;

 private:
  // One drive step's stage [t_a, t_a + h] (t_a the catch or t^n): the
  // angles (rad) at its start, midpoint and end, the midpoint's oar speed
  // omega (rad/s), the catch's ramp beta of the balance and the blade's
  // immersion (both 0..1).
  struct DriveStage {
    T t_a{0.0}, h{0.0}, theta_a{0.0}, beta{0.0}, immersion{0.0};
    T theta_m{0.0}, omega{0.0}, theta_b{0.0};
  };
  // The oar's speed (rad/s) at which the blade balances the handle force
  // scale * shape(sweep) at angle theta_m and boat speed u, times the
  // catch's ramp; any scalar S (the solve's one-direction Jet).
  template <typename S>
  S BalancedOmega(const S& theta_m, const S& u, const S& scale, const S& finish,
                  const S& factor) const;
  // The implicit midpoint rule theta_b = theta_a + h omega((theta_a +
  // theta_b) / 2) for st's theta_m, omega and theta_b.
  void SolveMidpoint(int rower, const T& u, const T& scale, DriveStage* st) const;
  // The step in which the drive ends (the finish angle or the drive's time
  // limit): the loads of its part in the drive, the finish's time, hands'
  // speed and extension, and the next catch.
  void FinishDrive(int rower, const DriveStage& st, const T& dt_s, const T& u,
                   RowerDriveStateT<T>* after, OarLoadsT<T>* loads) const;
  RowerPoseT<T> DrivePose(int rower, const T& theta_rad) const;
  RowerPoseT<T> RecoveryPose(int rower, const RowerDriveStateT<T>& s, const T& t_s,
                             T* theta_rad) const;
  void AppendMasses(int rower, const RowerPoseT<T>& pose, std::vector<PointMassT<T>>* out) const;

  CrewT<T> crew_;
  OarDrive oar_;
  HandleForceCurve curve_;
  T period_s_{0.0};
  double theta_catch_ = 0.0;
  std::vector<T> theta_finish_;
};
using CrewDrive = CrewDriveT<double>;
extern template class CrewDriveT<double>;

}  // namespace rowflow

#include "solver/body/crew_drive_impl.h"
