// Sculls, in three modes (oars.model); "dynamic", where the water decides
// the oar's speed, is in body/oar_drive.h and body/crew_drive.h:
//  - "prescribed" (paper section 2.3: the oarlock forces F_s and handle
//    forces F_m of eq. 17 are given): the handle force follows a force curve
//    against drive progress;
//  - "blade": the blade force follows from the blade's velocity relative to
//    the water (body/oar_blade.h), the handle force from the oar's moment
//    balance, and the rower's power from both.
// Each sculler pulls a pair of sculls symmetrically, each sweep rower one
// oar with the crew's sides alternating (oars.rig); lateral components
// cancel between the two sides and vertical components are neglected, so
// every force on boat and crew is along x_b. The factor 2 below is the
// number of oars per rower, n: 2 sculling, 1 sweep.
//
// The oar is a rigid, massless lever pivoting at the pin. With F_h the
// handle force per oar (normal to the shaft, from a force curve against
// drive progress), theta the oar angle (0 square to the hull, negative at
// the catch, blade toward the bow) and the blade at `outboard_m`:
//   blade normal force  F_b = F_h inboard / outboard       (moment balance)
//   on the rower's hands F_m = -2 F_h cos(theta) e_x        (toward the stern)
//   on the pins          F_s = 2 (F_h + F_b) cos(theta) e_x (toward the bow)
//   net on boat + crew   F_s + F_m = 2 F_b cos(theta) e_x
//   rower's power        P = 2 F_h inboard dtheta/dt  (as instrumented
//                        oarlocks report it: pin moment times angular speed)
// The oar angle follows the hands: sin(theta) = (x_hands - x_pin) / inboard,
// with the pin placed so that theta = catch_angle at the catch.
// In the blade mode the blade (at outboard_m from the pin) moves relative to
// the water at v = (U - outboard cos(theta) dtheta/dt, -outboard sin(theta)
// dtheta/dt) for boat speed U, the water's force F on it (both components,
// body/oar_blade.h) gives F_h = (F . n) outboard / inboard, and
//   on the rower's hands F_m = -2 F_h cos(theta) e_x
//   on the pins          F_s = 2 (F_x + F_h cos(theta)) e_x
//   net on boat + crew   2 F_x e_x,   power 2 F_h inboard dtheta/dt.
// The blade is in the water during the drive only, with the immersion
// rising and falling as quintic smooth steps over blade_entry_fraction of
// the drive at each end, and only while its face moves sternward through
// the water: the immersion is further scaled by a quintic smooth step of
// -(v . n) over blade_gate_speed_m_s (0: no gate), as a rower places the
// blade once the oar's sweep has caught up with the water and lifts it when
// it can no longer push.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "solver/body/oar_blade.h"
#include "solver/linalg/scalar.h"
#include "solver/linalg/smooth_step.h"

namespace rowflow {

struct OarOptions {
  std::string model = "prescribed";  // or "blade", "dynamic" (body/crew_drive.h)
  // "scull": a pair of sculls per rower; "sweep": one oar per rower, the
  // crew's sides alternating, so that in the planar model only the number
  // of oars changes.
  std::string rig = "scull";
  double oars_per_rower() const { return rig == "sweep" ? 1.0 : 2.0; }
  double inboard_m = 0.88;         // hands to pin along the shaft
  double outboard_m = 1.75;        // pin to the blade's centre of pressure
  double catch_angle_deg = -60.0;  // oar angle at the catch (blade toward the bow)
  // Handle force per oar against drive progress: "builtin" (a typical
  // sculling curve, peak at 40 % of the drive, C2 at both ends) or a CSV path with header
  // "drive_progress,handle_force_N" (the paper's measured input), scaled so
  // that its peak is peak_handle_force_N.
  std::string force_curve = "builtin";
  // The builtin curve's peak, as a fraction of the drive (prescribed and
  // blade modes: of its time; dynamic: of the oar's sweep from catch to
  // finish angle).
  double force_peak_fraction = 0.4;
  double peak_handle_force_N = 340.0;
  // If > 0, the peak is instead set so that each rower's mean power over a
  // cycle is this (W); the power depends only on the kinematics here, so the
  // scale is exact before the run.
  double target_power_W = 0.0;
  // Blade mode: the blade's law and its entry/exit, fraction of the drive.
  BladeLaw blade;
  double blade_entry_fraction = 0.08;
  double blade_gate_speed_m_s = 0.3;
  // Dynamic mode (body/crew_drive.h): the time over which the oar goes from
  // rest at the catch to the water's speed in the air, and then the blade
  // buries (s, each); the share of the recovery
  // over which the handle's finish speed dies out; the longest drive, as a
  // share of the cycle, before the blade is lifted wherever it is.
  double catch_time_s = 0.05;
  double recovery_blend_fraction = 0.3;
  double max_drive_fraction = 0.75;
  bool IsValid(std::string* error) const;
};

// Shape of the handle force over the drive, peak 1.
class HandleForceCurve {
 public:
  // Throws std::invalid_argument naming the file and line on bad CSV.
  explicit HandleForceCurve(const std::string& source, double peak_fraction = 0.4);
  // In [0, 1]; 0 outside the drive. Any scalar (double, ceres::Jet).
  template <typename T>
  T Shape(const T& drive_progress) const {
    return Shape(drive_progress, T(exponent_));
  }
  // The same with the builtin curve's exponent g given (ExponentFor of a
  // peak fraction carrying derivatives); a CSV curve ignores it.
  template <typename T>
  T Shape(const T& drive_progress, const T& exponent) const;
  // The builtin curve's g for a peak at `peak_fraction` of the drive:
  // peak^g = 1/2.
  template <typename T>
  static T ExponentFor(const T& peak_fraction) {
    using std::log;
    return std::log(0.5) / log(peak_fraction);
  }
  const std::string& source() const { return source_; }

 private:
  std::string source_;
  std::vector<double> progress_, shape_;  // CSV samples; empty for builtin
  double exponent_ = 0.0;                 // builtin: tau^g = 1/2 at the peak
};

template <typename T>
T HandleForceCurve::Shape(const T& tau, const T& exponent) const {
  using std::log;
  using std::pow;
  using std::sin;
  if (tau <= 0.0 || tau >= 1.0) return T(0.0);
  if (progress_.empty()) {
    // s^1.5 with s = sin(pi tau^g), tau^g = 1/2 at the peak (by default at
    // 40 % of the drive, as in measured sculling curves), its ends rounded
    // by a quintic smooth step of s / 0.3 so that the curve is C2 at the
    // catch and the finish (the gradients' time sums need that; s^1.5 alone
    // is only C1 there).
    const T s = sin(M_PI * pow(tau, exponent));
    return pow(s, 1.5) * SmoothStep5(T(s / 0.3));
  }
  if (tau <= progress_.front() || tau >= progress_.back()) return T(0.0);
  const auto it = std::upper_bound(progress_.begin(), progress_.end(), ValueOf(tau));
  const size_t k = it - progress_.begin();
  const T s = (tau - progress_[k - 1]) / (progress_[k] - progress_[k - 1]);
  return (1.0 - s) * shape_[k - 1] + s * shape_[k];
}

}  // namespace rowflow
