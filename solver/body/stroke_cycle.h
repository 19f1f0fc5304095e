// Parametric stroke cycle of a rower (paper section 2.3: the positions
// g_ij(t) of the body segments in the boat frame, from a kinematic model of
// the rower). The drive moves legs, trunk and arms in sequence, the recovery
// returns them in reverse order; each movement is a quintic smooth step in
// its own window, so that positions are C2 in time and periodic.
//
// Boat frame (as hull/hull_pose.h): x_b toward the bow, z_b up, origin at the
// hull's reference point on the deck plane. The rower faces the stern: during
// the drive the seat and the hands move toward the bow (+x_b).
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "solver/body/anthropometry.h"
#include "solver/body/measured_kinematics.h"
#include "solver/linalg/scalar.h"
#include "solver/linalg/smooth_step.h"

namespace rowflow {

// T is double in the forward model, a ceres::Jet for the gradients'
// derivatives in the cycle's shape (adjoint/crew_linearization.h); the
// stroke rate stays a double, since it sets the time step.
template <typename T>
struct StrokeCycleOptionsT {
  double stroke_rate_spm = 40.0;  // strokes per minute (period 1.5 s, paper 4.3)
  T drive_fraction{0.45};         // drive time / cycle time
  // Windows within the drive (fractions of the drive time) in which legs,
  // trunk and arms move from catch to finish: legs [0, drive_legs_end],
  // trunk [drive_trunk_start, drive_trunk_end], arms [drive_arms_start, 1].
  T drive_legs_end{0.65};
  T drive_trunk_start{0.2}, drive_trunk_end{0.85};
  T drive_arms_start{0.5};
  // Windows within the recovery: arms [0, recovery_arms_end], trunk
  // [recovery_trunk_start, recovery_trunk_end], legs [recovery_legs_start, 1].
  T recovery_arms_end{0.3};
  T recovery_trunk_start{0.1}, recovery_trunk_end{0.5};
  T recovery_legs_start{0.3};
  T seat_travel_m{0.62};  // hip travel, catch to finish
  // Trunk angle from the vertical, positive leaning toward the bow (back).
  T trunk_angle_catch_deg{-28.0}, trunk_angle_finish_deg{22.0};
  // Horizontal distance of the hands sternward of the shoulders.
  T arm_reach_catch_m{0.62}, arm_reach_finish_m{0.22};
  // Measured kinematics (body/measured_kinematics.h): a CSV path (absolute,
  // or relative to the working directory; the case reader resolves it
  // against the case file) replacing the parametric cycle above. Then the
  // file sets the segment positions and the drive ([0, its finish phase));
  // stroke_rate_spm and each rower's seat_x_m and phase_offset still apply,
  // drive_fraction and the windows, travel and angles do not. Empty: the
  // parametric cycle.
  std::string kinematics_csv;

  double period_s() const { return 60.0 / stroke_rate_spm; }
  bool IsValid(std::string* error) const;  // double only
  // The same options in scalar U (values only; derivatives zero).
  template <typename U>
  StrokeCycleOptionsT<U> Cast() const {
    StrokeCycleOptionsT<U> o;
    o.stroke_rate_spm = stroke_rate_spm;
    o.kinematics_csv = kinematics_csv;
    auto c = [](const T& x) { return U(ValueOf(x)); };
    o.drive_fraction = c(drive_fraction);
    o.drive_legs_end = c(drive_legs_end);
    o.drive_trunk_start = c(drive_trunk_start);
    o.drive_trunk_end = c(drive_trunk_end);
    o.drive_arms_start = c(drive_arms_start);
    o.recovery_arms_end = c(recovery_arms_end);
    o.recovery_trunk_start = c(recovery_trunk_start);
    o.recovery_trunk_end = c(recovery_trunk_end);
    o.recovery_legs_start = c(recovery_legs_start);
    o.seat_travel_m = c(seat_travel_m);
    o.trunk_angle_catch_deg = c(trunk_angle_catch_deg);
    o.trunk_angle_finish_deg = c(trunk_angle_finish_deg);
    o.arm_reach_catch_m = c(arm_reach_catch_m);
    o.arm_reach_finish_m = c(arm_reach_finish_m);
    return o;
  }
};
using StrokeCycleOptions = StrokeCycleOptionsT<double>;
template <>
bool StrokeCycleOptionsT<double>::IsValid(std::string* error) const;

// One rower: body mass and stature set the segment masses (de Leva 1996)
// and lengths (Winter 2009, Fig. 4.1 ratios); seat_x_m places the hip at
// mid seat travel; phase_offset delays this rower's cycle by that fraction
// of the period (0 = in time with the stroke).
template <typename T>
struct RowerBodyT {
  T mass_kg{90.0};
  double stature_m = 1.90;
  Sex sex = Sex::kMale;
  T seat_x_m{0.0};
  T phase_offset{0.0};
  template <typename U>
  RowerBodyT<U> Cast() const {
    return {U(ValueOf(mass_kg)), stature_m, sex, U(ValueOf(seat_x_m)), U(ValueOf(phase_offset))};
  }
};
using RowerBody = RowerBodyT<double>;

// Where the rower sits relative to the hull's deck plane, metres.
struct RowerMounting {
  double hip_height_m = 0.10;          // seat (hip joint) above the deck plane
  double heel_drop_m = 0.18;           // foot stretcher heel below the hip
  double handle_height_m = 0.27;       // hands (oar handles) above the deck plane
  double leg_extension_finish = 0.97;  // hip-ankle distance at the finish / leg length
};

// Segment centres of mass and hands of one rower at one instant, boat frame.
template <typename T>
struct RowerPoseT {
  std::array<Eigen::Matrix<T, 2, 1>, kNumSegments> segment_m;  // (x_b, z_b), by Segment
  Eigen::Matrix<T, 2, 1> hands_m = Eigen::Matrix<T, 2, 1>::Zero();
  T cycle_phase{0.0};     // [0, 1): 0 at the catch
  bool drive = false;
  T drive_progress{0.0};  // [0, 1] through the drive; 0 in the recovery
};
using RowerPose = RowerPoseT<double>;

template <typename T>
class StrokeCycleT {
 public:
  // Throws std::invalid_argument naming the option when options or body are
  // invalid, the legs cannot reach the stretcher, or the kinematics file is
  // unreadable (body/measured_kinematics.h). The checks run for T = double
  // only (a Jet-valued cycle is built from options already checked).
  StrokeCycleT(const StrokeCycleOptionsT<T>& options, const RowerMounting& mounting,
               const RowerBodyT<T>& body);
  RowerPoseT<T> PoseAt(double t_s) const;
  // The parametric cycle's pieces, for oars whose drive is decided by the
  // water (body/crew_drive.h): extension of legs, trunk and arms in [0, 1]
  // (0 at the catch) at drive progress tau (the drive's windows) or at
  // recovery progress tau (the recovery's windows, from the finish pose back
  // to the catch), and the pose at an extension. With `hands_x_m` the hands
  // sit there instead (the oar's handle) and the arms' segments between the
  // shoulders and it. Parametric cycles only.
  Eigen::Matrix<T, 3, 1> DriveExtension(const T& tau) const;
  Eigen::Matrix<T, 3, 1> RecoveryExtension(const T& tau) const;
  RowerPoseT<T> PoseAtExtension(const Eigen::Matrix<T, 3, 1>& e, const T* hands_x_m = nullptr) const;
  // The body following the handle: the extension at which the
  // hands have covered the fraction xi of their catch-to-finish travel.
  // Legs, trunk and arms share the handle's motion: the legs' share r_L is
  // 1 up to l0 and falls to 0 at drive_legs_end as a quintic smooth step, the
  // arms' share r_A rises from 0 at drive_arms_start to 1 at a1, the trunk
  // takes the rest, r_T = 1 - r_L - r_A; l0 and a1 follow from each part's
  // own travel (the integral of its share), so the hands reach the finish
  // exactly when every part does. At the catch the legs alone move the
  // handle, at the finish the arms alone. Throws std::invalid_argument
  // naming the windows when no such split exists (a share would turn
  // negative).
  Eigen::Matrix<T, 3, 1> HandleTravelExtension(const T& xi) const;
  // The hands' travel from catch to finish along x_b, m (its value, and in
  // the scalar type).
  double handle_travel_m() const;
  T HandleTravel_m() const;
  bool measured() const { return measured_ != nullptr; }
  const std::array<T, kNumSegments>& segment_masses_kg() const { return masses_kg_; }
  const StrokeCycleOptionsT<T>& options() const { return options_; }
  const RowerBodyT<T>& body() const { return body_; }

 private:
  // Extension of legs, trunk and arms in [0, 1] (0 at the catch) at a phase.
  Eigen::Matrix<T, 3, 1> Extension(const T& phase, bool* drive, T* drive_progress) const;

  StrokeCycleOptionsT<T> options_;
  RowerMounting mounting_;
  RowerBodyT<T> body_;
  std::array<T, kNumSegments> masses_kg_;
  std::shared_ptr<const MeasuredKinematics> measured_;  // null: parametric
  double thigh_m_ = 0, shank_m_ = 0, trunk_m_ = 0, head_m_ = 0;
  Eigen::Matrix<T, 2, 1> ankle_m_;  // fixed on the stretcher
};
using StrokeCycle = StrokeCycleT<double>;

}  // namespace rowflow

#include "solver/body/stroke_cycle_impl.h"
