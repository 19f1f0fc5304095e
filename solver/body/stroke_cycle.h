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
#include "solver/linalg/smooth_step.h"

namespace rowflow {

struct StrokeCycleOptions {
  double stroke_rate_spm = 40.0;  // strokes per minute (period 1.5 s, paper 4.3)
  double drive_fraction = 0.45;   // drive time / cycle time
  // Windows within the drive (fractions of the drive time) in which legs,
  // trunk and arms move from catch to finish: legs [0, drive_legs_end],
  // trunk [drive_trunk_start, drive_trunk_end], arms [drive_arms_start, 1].
  double drive_legs_end = 0.65;
  double drive_trunk_start = 0.2, drive_trunk_end = 0.85;
  double drive_arms_start = 0.5;
  // Windows within the recovery: arms [0, recovery_arms_end], trunk
  // [recovery_trunk_start, recovery_trunk_end], legs [recovery_legs_start, 1].
  double recovery_arms_end = 0.3;
  double recovery_trunk_start = 0.1, recovery_trunk_end = 0.5;
  double recovery_legs_start = 0.3;
  double seat_travel_m = 0.62;  // hip travel, catch to finish
  // Trunk angle from the vertical, positive leaning toward the bow (back).
  double trunk_angle_catch_deg = -28.0, trunk_angle_finish_deg = 22.0;
  // Horizontal distance of the hands sternward of the shoulders.
  double arm_reach_catch_m = 0.62, arm_reach_finish_m = 0.22;
  // Measured kinematics (body/measured_kinematics.h): a CSV path (absolute,
  // or relative to the working directory; the case reader resolves it
  // against the case file) replacing the parametric cycle above. Then the
  // file sets the segment positions and the drive ([0, its finish phase));
  // stroke_rate_spm and each rower's seat_x_m and phase_offset still apply,
  // drive_fraction and the windows, travel and angles do not. Empty: the
  // parametric cycle.
  std::string kinematics_csv;

  double period_s() const { return 60.0 / stroke_rate_spm; }
  bool IsValid(std::string* error) const;
};

// One rower: body mass and stature set the segment masses (de Leva 1996)
// and lengths (Winter 2009, Fig. 4.1 ratios); seat_x_m places the hip at
// mid seat travel; phase_offset delays this rower's cycle by that fraction
// of the period (0 = in time with the stroke).
struct RowerBody {
  double mass_kg = 90.0;
  double stature_m = 1.90;
  Sex sex = Sex::kMale;
  double seat_x_m = 0.0;
  double phase_offset = 0.0;
};

// Where the rower sits relative to the hull's deck plane, metres.
struct RowerMounting {
  double hip_height_m = 0.10;          // seat (hip joint) above the deck plane
  double heel_drop_m = 0.18;           // foot stretcher heel below the hip
  double handle_height_m = 0.27;       // hands (oar handles) above the deck plane
  double leg_extension_finish = 0.97;  // hip-ankle distance at the finish / leg length
};

// Segment centres of mass and hands of one rower at one instant, boat frame.
struct RowerPose {
  std::array<Eigen::Vector2d, kNumSegments> segment_m;  // (x_b, z_b), by Segment
  Eigen::Vector2d hands_m = Eigen::Vector2d::Zero();
  double cycle_phase = 0.0;     // [0, 1): 0 at the catch
  bool drive = false;
  double drive_progress = 0.0;  // [0, 1] through the drive; 0 in the recovery
};

class StrokeCycle {
 public:
  // Throws std::invalid_argument naming the option when options or body are
  // invalid, the legs cannot reach the stretcher, or the kinematics file is
  // unreadable (body/measured_kinematics.h).
  StrokeCycle(const StrokeCycleOptions& options, const RowerMounting& mounting,
              const RowerBody& body);
  RowerPose PoseAt(double t_s) const;
  const std::array<double, kNumSegments>& segment_masses_kg() const { return masses_kg_; }
  const StrokeCycleOptions& options() const { return options_; }
  const RowerBody& body() const { return body_; }

 private:
  // Extension of legs, trunk and arms in [0, 1] (0 at the catch) at a phase.
  Eigen::Vector3d Extension(double phase, bool* drive, double* drive_progress) const;

  StrokeCycleOptions options_;
  RowerMounting mounting_;
  RowerBody body_;
  std::array<double, kNumSegments> masses_kg_;
  std::shared_ptr<const MeasuredKinematics> measured_;  // null: parametric
  double thigh_m_, shank_m_, trunk_m_, head_m_;
  Eigen::Vector2d ankle_m_;  // fixed on the stretcher
};


}  // namespace rowflow
