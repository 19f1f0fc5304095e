#include "solver/body/stroke_cycle.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace rowflow {

namespace {
double Window(double tau, double start, double end) {
  return SmoothStep5((tau - start) / (end - start));
}
}  // namespace

bool StrokeCycleOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    *error = m;
    return false;
  };
  if (!(stroke_rate_spm >= 10 && stroke_rate_spm <= 60))
    return fail(fmt::format("stroke.rate_spm = {}: allowed [10, 60]", stroke_rate_spm));
  if (!(drive_fraction >= 0.2 && drive_fraction <= 0.8))
    return fail(fmt::format("stroke.drive_fraction = {}: allowed [0.2, 0.8]", drive_fraction));
  auto window = [&](const char* name, double a, double b) {
    if (!(a >= 0 && b <= 1 && b - a >= 0.05))
      return fail(fmt::format("stroke.{}: window [{}, {}] must lie in [0, 1] and be at least "
                              "0.05 long",
                              name, a, b));
    return true;
  };
  if (!window("drive legs", 0.0, drive_legs_end)) return false;
  if (!window("drive trunk", drive_trunk_start, drive_trunk_end)) return false;
  if (!window("drive arms", drive_arms_start, 1.0)) return false;
  if (!window("recovery arms", 0.0, recovery_arms_end)) return false;
  if (!window("recovery trunk", recovery_trunk_start, recovery_trunk_end)) return false;
  if (!window("recovery legs", recovery_legs_start, 1.0)) return false;
  if (!(seat_travel_m >= 0 && seat_travel_m <= 0.9))
    return fail(fmt::format("stroke.seat_travel_m = {}: allowed [0, 0.9]", seat_travel_m));
  if (!(std::abs(trunk_angle_catch_deg) <= 60 && std::abs(trunk_angle_finish_deg) <= 60))
    return fail(fmt::format("stroke.trunk_angle_catch_deg / trunk_angle_finish_deg = {} / {}: "
                            "allowed [-60, 60]",
                            trunk_angle_catch_deg, trunk_angle_finish_deg));
  if (!(arm_reach_catch_m >= 0 && arm_reach_catch_m <= 1 && arm_reach_finish_m >= 0 &&
        arm_reach_finish_m <= 1))
    return fail(fmt::format("stroke.arm_reach_catch_m / arm_reach_finish_m = {} / {}: allowed "
                            "[0, 1]",
                            arm_reach_catch_m, arm_reach_finish_m));
  return true;
}

StrokeCycle::StrokeCycle(const StrokeCycleOptions& o, const RowerMounting& mount,
                         const RowerBody& body)
    : options_(o), mounting_(mount), body_(body) {
  std::string error;
  if (!o.IsValid(&error)) throw std::invalid_argument(error);
  if (!(body.mass_kg >= 30 && body.mass_kg <= 150))
    throw std::invalid_argument(fmt::format("rower mass_kg = {}: allowed [30, 150]", body.mass_kg));
  if (!(body.stature_m >= 1.4 && body.stature_m <= 2.2))
    throw std::invalid_argument(
        fmt::format("rower stature_m = {}: allowed [1.4, 2.2]", body.stature_m));
  const auto fractions = SegmentMassFractions(body.sex);
  for (int k = 0; k < kNumSegments; ++k) masses_kg_[k] = fractions[k] * body.mass_kg;
  if (!o.kinematics_csv.empty()) {
    measured_ = std::make_shared<const MeasuredKinematics>(o.kinematics_csv);
    return;
  }
  // Winter (2009) Fig. 4.1: thigh 0.245 H, shank 0.246 H, hip to shoulder
  // 0.288 H (0.818 H - 0.530 H), shoulder to head centre 0.118 H.
  const double h = body.stature_m;
  thigh_m_ = 0.245 * h;
  shank_m_ = 0.246 * h;
  trunk_m_ = 0.288 * h;
  head_m_ = 0.118 * h;
  // Stretcher: at the finish the hip is seat_travel/2 bowward of seat_x and
  // the legs are extended to leg_extension_finish of their length.
  const double reach = mount.leg_extension_finish * (thigh_m_ + shank_m_);
  const double dz = mount.heel_drop_m;
  if (reach <= dz) throw std::invalid_argument("rower legs too short for the heel drop");
  const double dx = std::sqrt(reach * reach - dz * dz);
  ankle_m_ = {body.seat_x_m + 0.5 * o.seat_travel_m - dx, mount.hip_height_m - dz};
  const double catch_dist =
      std::hypot(dx - o.seat_travel_m, dz);  // hip-ankle distance at the catch
  if (catch_dist < 0.25 * (thigh_m_ + shank_m_))
    throw std::invalid_argument(fmt::format(
        "stroke.seat_travel_m = {}: the knees would fold beyond the body's range (hip-ankle "
        "distance {:.3f} m at the catch)",
        o.seat_travel_m, catch_dist));
}

Eigen::Vector3d StrokeCycle::Extension(double phase, bool* drive, double* progress) const {
  const StrokeCycleOptions& o = options_;
  if (phase < o.drive_fraction) {
    const double tau = phase / o.drive_fraction;
    *drive = true;
    *progress = tau;
    return {Window(tau, 0.0, o.drive_legs_end), Window(tau, o.drive_trunk_start, o.drive_trunk_end),
            Window(tau, o.drive_arms_start, 1.0)};
  }
  const double tau = (phase - o.drive_fraction) / (1.0 - o.drive_fraction);
  *drive = false;
  *progress = 0.0;
  return {1.0 - Window(tau, o.recovery_legs_start, 1.0),
          1.0 - Window(tau, o.recovery_trunk_start, o.recovery_trunk_end),
          1.0 - Window(tau, 0.0, o.recovery_arms_end)};
}

RowerPose StrokeCycle::PoseAt(double t_s) const {
  const StrokeCycleOptions& o = options_;
  RowerPose pose;
  double phase = t_s / o.period_s() - body_.phase_offset;
  phase -= std::floor(phase);
  pose.cycle_phase = phase;
  if (measured_) {
    pose.segment_m = measured_->SegmentsAt(phase);
    for (auto& s : pose.segment_m) s.x() += body_.seat_x_m;
    pose.hands_m = pose.segment_m[static_cast<int>(Segment::kHands)];
    pose.drive = phase < measured_->finish_phase();
    pose.drive_progress = pose.drive ? phase / measured_->finish_phase() : 0.0;
    return pose;
  }
  const Eigen::Vector3d e = Extension(phase, &pose.drive, &pose.drive_progress);
  // Hip on the seat; knee from the two-link leg, bent upward.
  const Eigen::Vector2d hip(body_.seat_x_m + o.seat_travel_m * (e[0] - 0.5),
                            mounting_.hip_height_m);
  const Eigen::Vector2d d = hip - ankle_m_;
  const double dist = d.norm();
  const double cos_a = std::clamp(
      (shank_m_ * shank_m_ + dist * dist - thigh_m_ * thigh_m_) / (2 * shank_m_ * dist), -1.0, 1.0);
  const double ang = std::atan2(d.y(), d.x()) + std::acos(cos_a);
  const Eigen::Vector2d knee = ankle_m_ + shank_m_ * Eigen::Vector2d(std::cos(ang), std::sin(ang));
  const double trunk_rad =
      (o.trunk_angle_catch_deg + (o.trunk_angle_finish_deg - o.trunk_angle_catch_deg) * e[1]) *
      M_PI / 180.0;
  const Eigen::Vector2d along(std::sin(trunk_rad), std::cos(trunk_rad));
  const Eigen::Vector2d shoulder = hip + trunk_m_ * along;
  const double reach = o.arm_reach_catch_m + (o.arm_reach_finish_m - o.arm_reach_catch_m) * e[2];
  pose.hands_m = {shoulder.x() - reach, mounting_.handle_height_m};
  // Centres of mass along the segments (Winter 2009 Table 4.1: thigh and
  // shank 0.433 from the proximal joint; trunk at mid length). The arms have
  // no elbow in this model: upper arms and forearms sit at 0.25 and 0.70 of
  // the way from shoulder to hands.
  auto& s = pose.segment_m;
  s[static_cast<int>(Segment::kHead)] = shoulder + head_m_ * along;
  s[static_cast<int>(Segment::kTrunk)] = 0.5 * (hip + shoulder);
  s[static_cast<int>(Segment::kUpperArms)] = shoulder + 0.25 * (pose.hands_m - shoulder);
  s[static_cast<int>(Segment::kForearms)] = shoulder + 0.70 * (pose.hands_m - shoulder);
  s[static_cast<int>(Segment::kHands)] = pose.hands_m;
  s[static_cast<int>(Segment::kThighs)] = hip + 0.433 * (knee - hip);
  s[static_cast<int>(Segment::kShanks)] = knee + 0.433 * (ankle_m_ - knee);
  s[static_cast<int>(Segment::kFeet)] = ankle_m_;
  return pose;
}

}  // namespace rowflow
