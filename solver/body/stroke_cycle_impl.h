// Definitions of StrokeCycleT (body/stroke_cycle.h), for any scalar type.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <type_traits>

namespace rowflow {

namespace stroke_cycle_internal {
template <typename T>
T Window(const T& tau, const T& start, const T& end) {
  return SmoothStep5(T((tau - start) / (end - start)));
}
}  // namespace stroke_cycle_internal

template <typename T>
StrokeCycleT<T>::StrokeCycleT(const StrokeCycleOptionsT<T>& o, const RowerMounting& mount,
                              const RowerBodyT<T>& body)
    : options_(o), mounting_(mount), body_(body) {
  using std::hypot;
  using std::sqrt;
  constexpr bool checked = std::is_same_v<T, double>;
  if constexpr (checked) {
    std::string error;
    if (!o.IsValid(&error)) throw std::invalid_argument(error);
    if (!(body.mass_kg >= 30 && body.mass_kg <= 150))
      throw std::invalid_argument(fmt::format("rower mass_kg = {}: allowed [30, 150]", body.mass_kg));
    if (!(body.stature_m >= 1.4 && body.stature_m <= 2.2))
      throw std::invalid_argument(
          fmt::format("rower stature_m = {}: allowed [1.4, 2.2]", body.stature_m));
  }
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
  ankle_m_ = {body.seat_x_m + 0.5 * o.seat_travel_m - dx, T(mount.hip_height_m - dz)};
  if constexpr (checked) {
    const double catch_dist =
        std::hypot(dx - o.seat_travel_m, dz);  // hip-ankle distance at the catch
    if (catch_dist < 0.25 * (thigh_m_ + shank_m_))
      throw std::invalid_argument(fmt::format(
          "stroke.seat_travel_m = {}: the knees would fold beyond the body's range (hip-ankle "
          "distance {:.3f} m at the catch)",
          o.seat_travel_m, catch_dist));
  }
}

template <typename T>
Eigen::Matrix<T, 3, 1> StrokeCycleT<T>::DriveExtension(const T& tau) const {
  using stroke_cycle_internal::Window;
  const StrokeCycleOptionsT<T>& o = options_;
  return {Window(tau, T(0.0), o.drive_legs_end), Window(tau, o.drive_trunk_start, o.drive_trunk_end),
          Window(tau, o.drive_arms_start, T(1.0))};
}

template <typename T>
Eigen::Matrix<T, 3, 1> StrokeCycleT<T>::RecoveryExtension(const T& tau) const {
  using stroke_cycle_internal::Window;
  const StrokeCycleOptionsT<T>& o = options_;
  return {1.0 - Window(tau, o.recovery_legs_start, T(1.0)),
          1.0 - Window(tau, o.recovery_trunk_start, o.recovery_trunk_end),
          1.0 - Window(tau, T(0.0), o.recovery_arms_end)};
}

template <typename T>
Eigen::Matrix<T, 3, 1> StrokeCycleT<T>::Extension(const T& phase, bool* drive, T* progress) const {
  const StrokeCycleOptionsT<T>& o = options_;
  if (phase < o.drive_fraction) {
    const T tau = phase / o.drive_fraction;
    *drive = true;
    *progress = tau;
    return DriveExtension(tau);
  }
  *drive = false;
  *progress = T(0.0);
  return RecoveryExtension(T((phase - o.drive_fraction) / (1.0 - o.drive_fraction)));
}

template <typename T>
RowerPoseT<T> StrokeCycleT<T>::PoseAt(double t_s) const {
  using std::floor;
  const StrokeCycleOptionsT<T>& o = options_;
  RowerPoseT<T> pose;
  T phase = t_s / o.period_s() - body_.phase_offset;
  phase -= floor(phase);
  pose.cycle_phase = phase;
  if (measured_) {
    pose.segment_m = measured_->SegmentsAt(phase);
    for (auto& s : pose.segment_m) s.x() += body_.seat_x_m;
    pose.hands_m = pose.segment_m[static_cast<int>(Segment::kHands)];
    pose.drive = phase < measured_->finish_phase();
    pose.drive_progress = pose.drive ? T(phase / measured_->finish_phase()) : T(0.0);
    return pose;
  }
  bool drive = false;
  T progress(0.0);
  const Eigen::Matrix<T, 3, 1> e = Extension(phase, &drive, &progress);
  RowerPoseT<T> out = PoseAtExtension(e);
  out.cycle_phase = phase;
  out.drive = drive;
  out.drive_progress = progress;
  return out;
}

template <typename T>
RowerPoseT<T> StrokeCycleT<T>::PoseAtExtension(const Eigen::Matrix<T, 3, 1>& e,
                                               const T* hands_x_m) const {
  using std::acos;
  using std::atan2;
  using std::cos;
  using std::sin;
  using std::sqrt;
  using V2 = Eigen::Matrix<T, 2, 1>;
  const StrokeCycleOptionsT<T>& o = options_;
  RowerPoseT<T> pose;
  // Hip on the seat; knee from the two-link leg, bent upward.
  const V2 hip(body_.seat_x_m + o.seat_travel_m * (e[0] - 0.5), T(mounting_.hip_height_m));
  const V2 d = hip - ankle_m_;
  const T dist = sqrt(d.x() * d.x() + d.y() * d.y());
  T cos_a = (shank_m_ * shank_m_ + dist * dist - thigh_m_ * thigh_m_) / (2 * shank_m_ * dist);
  if (cos_a < -1.0) cos_a = T(-1.0);
  if (cos_a > 1.0) cos_a = T(1.0);
  const T ang = atan2(d.y(), d.x()) + acos(cos_a);
  const V2 knee = ankle_m_ + shank_m_ * V2(cos(ang), sin(ang));
  const T trunk_rad =
      (o.trunk_angle_catch_deg + (o.trunk_angle_finish_deg - o.trunk_angle_catch_deg) * e[1]) *
      M_PI / 180.0;
  const V2 along(sin(trunk_rad), cos(trunk_rad));
  const V2 shoulder = hip + trunk_m_ * along;
  const T reach = o.arm_reach_catch_m + (o.arm_reach_finish_m - o.arm_reach_catch_m) * e[2];
  pose.hands_m = {hands_x_m ? *hands_x_m : T(shoulder.x() - reach), T(mounting_.handle_height_m)};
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

namespace rowflow {

namespace stroke_cycle_internal {
// The integral of the quintic smooth step from 0 to u (u for u >= 1 less
// 1/2), for any scalar.
template <typename T>
T SmoothStep5Integral(const T& u) {
  if (u <= 0.0) return T(0.0);
  if (u >= 1.0) return T(u - 0.5);
  const T u4 = u * u * u * u;
  return u4 * (2.5 + u * (-3.0 + u));
}
}  // namespace stroke_cycle_internal

template <typename T>
T StrokeCycleT<T>::HandleTravel_m() const {
  using std::sin;
  const StrokeCycleOptionsT<T>& o = options_;
  const double deg = M_PI / 180.0;
  return o.seat_travel_m +
         trunk_m_ * (sin(o.trunk_angle_finish_deg * deg) - sin(o.trunk_angle_catch_deg * deg)) +
         o.arm_reach_catch_m - o.arm_reach_finish_m;
}

template <typename T>
double StrokeCycleT<T>::handle_travel_m() const {
  return ValueOf(HandleTravel_m());
}

template <typename T>
Eigen::Matrix<T, 3, 1> StrokeCycleT<T>::HandleTravelExtension(const T& xi) const {
  using std::asin;
  using std::sin;
  using stroke_cycle_internal::SmoothStep5Integral;
  const StrokeCycleOptionsT<T>& o = options_;
  const double deg = M_PI / 180.0;
  const T a_c = o.trunk_angle_catch_deg * deg, a_f = o.trunk_angle_finish_deg * deg;
  const T total = HandleTravel_m();
  const T legs = o.seat_travel_m / total;
  const T arms = (o.arm_reach_catch_m - o.arm_reach_finish_m) / total;
  const T l1 = o.drive_legs_end, l0 = 2.0 * legs - l1;
  const T a0 = o.drive_arms_start, a1 = 2.0 * (1.0 - arms) - a0;
  if (!(legs > 1e-3 && arms > 1e-3 && 1.0 - legs - arms > 1e-3 && l0 >= 0.0 && l0 <= l1 &&
        a1 >= a0 && a1 <= 1.0))
    throw std::invalid_argument(fmt::format(
        "the body cannot follow the handle: legs, trunk and arms move the hands {:.3f}, {:.3f} "
        "and {:.3f} of their travel, which needs stroke.drive_legs_end = {} in [{:.3f}, {:.3f}] "
        "and stroke.drive_arms_start = {} in [{:.3f}, {:.3f}] (dynamic oars: fractions of the "
        "handle travel)",
        ValueOf(legs), ValueOf(1.0 - legs - arms), ValueOf(arms), ValueOf(l1), ValueOf(legs),
        ValueOf(2.0 * legs), ValueOf(a0), ValueOf(1.0 - 2.0 * arms), ValueOf(1.0 - arms)));
  const T x = xi <= 0.0 ? T(0.0) : xi >= 1.0 ? T(1.0) : xi;
  const T dl = l1 - l0 > 1e-12 ? T(l1 - l0) : T(1e-12);
  const T da = a1 - a0 > 1e-12 ? T(a1 - a0) : T(1e-12);
  const T r_legs = x - (l1 - l0) * SmoothStep5Integral(T((x - l0) / dl));
  const T r_arms = (a1 - a0) * SmoothStep5Integral(T((x - a0) / da));
  const T r_trunk = x - r_legs - r_arms;
  T s = sin(a_c) + total * r_trunk / trunk_m_;
  if (s < -1.0) s = T(-1.0);
  if (s > 1.0) s = T(1.0);
  return {r_legs / legs, (asin(s) - a_c) / (a_f - a_c), r_arms / arms};
}

}  // namespace rowflow
