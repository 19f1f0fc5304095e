// Definitions of CrewT (body/crew.h), for any scalar type.
#pragma once

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <type_traits>

namespace rowflow {

template <typename T>
CrewT<T>::CrewT(const CrewOptionsT<T>& o) : options_(o), curve_(o.oars.force_curve, o.oars.force_peak_fraction) {
  using std::sin;
  constexpr bool checked = std::is_same_v<T, double>;
  if constexpr (checked) {
    std::string error;
    if (!o.IsValid(&error)) throw std::invalid_argument(error);
  }
  const double period = o.stroke.period_s();
  for (size_t i = 0; i < o.rowers.size(); ++i) {
    cycles_.emplace_back(o.stroke, o.mounting, o.rowers[i]);
    // Pin so that theta = catch_angle at this rower's catch (phase 0, at
    // the offset's time; where the hands are at the catch does not depend
    // on the offset).
    const RowerPoseT<T> at_catch = cycles_.back().PoseAt(ValueOf(o.rowers[i].phase_offset) * period);
    pin_x_m_.push_back(at_catch.hands_m.x() -
                       o.oars.inboard_m * std::sin(o.oars.catch_angle_deg * M_PI / 180.0));
  }
  if constexpr (checked) {
    for (size_t i = 0; i < cycles_.size(); ++i) {
      // The hands must stay within the inboard's reach over the cycle.
      for (int k = 0; k < 200; ++k) {
        const RowerPose pose = cycles_[i].PoseAt(period * k / 200.0);
        const double s = (pose.hands_m.x() - pin_x_m_[i]) / o.oars.inboard_m;
        if (std::abs(s) > 0.98)
          throw std::invalid_argument(fmt::format(
              "rower {}: the hands travel {:.3f} m past the pin, beyond the inboard of {} m "
              "(oars.inboard_m, stroke.seat_travel_m, stroke.arm_reach_*)",
              i, pose.hands_m.x() - pin_x_m_[i], o.oars.inboard_m));
      }
    }
  }
  force_exponent_ = HandleForceCurve::ExponentFor(
      o.force_peak_fraction ? *o.force_peak_fraction : T(o.oars.force_peak_fraction));
  peak_force_N_ = T(o.oars.model == "blade" ? 0.0 : o.oars.peak_handle_force_N);
  // (The dynamic oars' power depends on the boat speed: this is their first
  // guess, model/scull_model.h refines it stroke by stroke.)
  if (o.oars.target_power_W > 0 && !cycles_.empty())
    peak_force_N_ = o.oars.target_power_W / PowerPerPeakNewton();
}

template <typename T>
T CrewT<T>::total_mass_kg() const {
  T m(0.0);
  for (const auto& c : cycles_) m += c.body().mass_kg;
  return m;
}

template <typename T>
T CrewT<T>::OarAngle(int i, const RowerPoseT<T>& pose) const {
  using std::asin;
  return asin((pose.hands_m.x() - pin_x_m_[i]) / options_.oars.inboard_m);
}

template <typename T>
T CrewT<T>::PowerPerPeakNewton() const {
  // 2 shape(tau) inboard dtheta, integrated over a cycle by the midpoint rule
  // (the force curve is zero at both ends of the drive and drive_progress is
  // 0 in the recovery).
  const int n = 4000;
  const double period = period_s();
  T work(0.0);
  T theta_prev = OarAngle(0, cycles_[0].PoseAt(0.0));
  for (int k = 1; k <= n; ++k) {
    const double t = period * k / n;
    const RowerPoseT<T> mid = cycles_[0].PoseAt(t - 0.5 * period / n);
    const T theta = OarAngle(0, cycles_[0].PoseAt(t));
    work += options_.oars.oars_per_rower() * curve_.Shape(mid.drive_progress, force_exponent_) * options_.oars.inboard_m * (theta - theta_prev);
    theta_prev = theta;
  }
  return work / period;
}

template <typename T>
std::vector<PointMassT<T>> CrewT<T>::MassesAt(double t) const {
  std::vector<PointMassT<T>> masses;
  for (const StrokeCycleT<T>& c : cycles_) {
    const RowerPoseT<T> pose = c.PoseAt(t);
    for (int k = 0; k < kNumSegments; ++k)
      masses.push_back({c.segment_masses_kg()[k], pose.segment_m[k]});
  }
  return masses;
}

template <typename T>
CrewStateT<T> CrewT<T>::StateAt(double t, double boat_speed_m_s) const {
  using std::cos;
  using std::sin;
  using V2 = Eigen::Matrix<T, 2, 1>;
  CrewStateT<T> st;
  const OarOptions& oar = options_.oars;
  const double h = 1e-5;  // s, for dtheta/dt
  for (size_t i = 0; i < cycles_.size(); ++i) {
    const RowerPoseT<T> pose = cycles_[i].PoseAt(t);
    const auto& m = cycles_[i].segment_masses_kg();
    for (int k = 0; k < kNumSegments; ++k) st.masses.push_back({m[k], pose.segment_m[k]});
    RowerOarStateT<T> os;
    os.oar_angle_rad = OarAngle(static_cast<int>(i), pose);
    const T theta_dot = (OarAngle(static_cast<int>(i), cycles_[i].PoseAt(t + h)) -
                         OarAngle(static_cast<int>(i), cycles_[i].PoseAt(t - h))) /
                        (2 * h);
    const T c = cos(os.oar_angle_rad), sn = sin(os.oar_angle_rad);
    T blade_fx(0.0);  // water's force on one blade along x_b
    if (oar.model == "blade") {
      if constexpr (std::is_same_v<T, double>) {
        const Eigen::Vector2d v(boat_speed_m_s - oar.outboard_m * c * theta_dot,
                                -oar.outboard_m * sn * theta_dot);
        double immersion = 0;
        if (pose.drive) {
          const double e = oar.blade_entry_fraction;
          immersion =
              SmoothStep5(pose.drive_progress / e) * SmoothStep5((1 - pose.drive_progress) / e);
          // The blade is buried only while its face moves sternward through
          // the water (v . n < 0): no backwatering at the catch and finish.
          if (oar.blade_gate_speed_m_s > 0) {
            const double v_n = v.x() * c + v.y() * sn;
            immersion *= SmoothStep5(-v_n / oar.blade_gate_speed_m_s);
          }
        }
        const BladeForce f = ComputeBladeForce(oar.blade, os.oar_angle_rad, v, immersion);
        os.handle_force_N = f.normal_force_N * oar.outboard_m / oar.inboard_m;
        blade_fx = f.force_N.x();
        os.blade_slip_m_s = immersion > 0 ? v.norm() : 0.0;
        os.blade_loss_W = -oar.oars_per_rower() * f.force_N.dot(v);
        os.angle_of_attack_deg = f.angle_of_attack_rad * 180 / M_PI;
      } else {
        throw std::logic_error("the crew's derivatives do not cover oars.model = \"blade\"");
      }
    } else {
      os.handle_force_N = pose.drive ? T(peak_force_N_ * curve_.Shape(pose.drive_progress, force_exponent_)) : T(0.0);
      blade_fx = os.handle_force_N * oar.inboard_m / oar.outboard_m * c;
    }
    os.power_W = oar.oars_per_rower() * os.handle_force_N * oar.inboard_m * theta_dot;
    os.propulsive_force_N = oar.oars_per_rower() * blade_fx;
    const T pin_fx = oar.oars_per_rower() * (blade_fx + os.handle_force_N * c);
    const T hands_fx = -oar.oars_per_rower() * os.handle_force_N * c;
    os.hands_force_x_N = hands_fx;
    const V2 pin(pin_x_m_[i], T(options_.mounting.handle_height_m));
    st.oar_wrench_body.force_N.x() += pin_fx + hands_fx;
    st.oar_wrench_body.moment_Nm += Cross2<T>(pin, V2(pin_fx, T(0.0))) +
                                    Cross2<T>(pose.hands_m, V2(hands_fx, T(0.0)));
    st.oars.push_back(os);
  }
  return st;
}

}  // namespace rowflow
