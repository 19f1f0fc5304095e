#include "solver/body/crew.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace rowflow {

bool CrewOptions::IsValid(std::string* error) const {
  if (!stroke.IsValid(error) || !oars.IsValid(error)) return false;
  for (size_t i = 0; i < rowers.size(); ++i)
    if (!(rowers[i].phase_offset >= -0.5 && rowers[i].phase_offset <= 0.5)) {
      *error = fmt::format("crew.phase_offsets[{}] = {}: allowed [-0.5, 0.5] (fraction of the "
                           "cycle)",
                           i, rowers[i].phase_offset);
      return false;
    }
  return true;
}

Crew::Crew(const CrewOptions& o) : options_(o), curve_(o.oars.force_curve) {
  std::string error;
  if (!o.IsValid(&error)) throw std::invalid_argument(error);
  const double period = o.stroke.period_s();
  for (size_t i = 0; i < o.rowers.size(); ++i) {
    cycles_.emplace_back(o.stroke, o.mounting, o.rowers[i]);
    // Pin so that theta = catch_angle at this rower's catch (phase 0).
    const RowerPose at_catch = cycles_.back().PoseAt(o.rowers[i].phase_offset * period);
    pin_x_m_.push_back(at_catch.hands_m.x() -
                       o.oars.inboard_m * std::sin(o.oars.catch_angle_deg * M_PI / 180.0));
  }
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
  peak_force_N_ = o.oars.model == "blade" ? 0.0 : o.oars.peak_handle_force_N;
  if (o.oars.target_power_W > 0 && !cycles_.empty())
    peak_force_N_ = o.oars.target_power_W / PowerPerPeakNewton();
}

double Crew::total_mass_kg() const {
  double m = 0;
  for (const auto& c : cycles_) m += c.body().mass_kg;
  return m;
}

double Crew::OarAngle(int i, const RowerPose& pose) const {
  return std::asin((pose.hands_m.x() - pin_x_m_[i]) / options_.oars.inboard_m);
}

double Crew::PowerPerPeakNewton() const {
  // 2 shape(tau) inboard dtheta, integrated over a cycle by the midpoint rule
  // (the force curve is zero at both ends of the drive and drive_progress is
  // 0 in the recovery).
  const int n = 4000;
  const double period = period_s();
  double work = 0;
  double theta_prev = OarAngle(0, cycles_[0].PoseAt(0.0));
  for (int k = 1; k <= n; ++k) {
    const double t = period * k / n;
    const RowerPose mid = cycles_[0].PoseAt(t - 0.5 * period / n);
    const double theta = OarAngle(0, cycles_[0].PoseAt(t));
    work += 2 * curve_.Shape(mid.drive_progress) * options_.oars.inboard_m * (theta - theta_prev);
    theta_prev = theta;
  }
  return work / period;
}

std::vector<PointMass> Crew::MassesAt(double t) const {
  std::vector<PointMass> masses;
  for (const StrokeCycle& c : cycles_) {
    const RowerPose pose = c.PoseAt(t);
    for (int k = 0; k < kNumSegments; ++k)
      masses.push_back({c.segment_masses_kg()[k], pose.segment_m[k]});
  }
  return masses;
}

CrewState Crew::StateAt(double t, double boat_speed_m_s) const {
  CrewState st;
  const OarOptions& oar = options_.oars;
  const double h = 1e-5;  // s, for dtheta/dt
  for (size_t i = 0; i < cycles_.size(); ++i) {
    const RowerPose pose = cycles_[i].PoseAt(t);
    const auto& m = cycles_[i].segment_masses_kg();
    for (int k = 0; k < kNumSegments; ++k) st.masses.push_back({m[k], pose.segment_m[k]});
    RowerOarState os;
    os.oar_angle_rad = OarAngle(static_cast<int>(i), pose);
    const double theta_dot = (OarAngle(static_cast<int>(i), cycles_[i].PoseAt(t + h)) -
                              OarAngle(static_cast<int>(i), cycles_[i].PoseAt(t - h))) /
                             (2 * h);
    const double c = std::cos(os.oar_angle_rad), sn = std::sin(os.oar_angle_rad);
    double blade_fx = 0;  // water's force on one blade along x_b
    if (oar.model == "blade") {
      const Eigen::Vector2d v(boat_speed_m_s - oar.outboard_m * c * theta_dot,
                              -oar.outboard_m * sn * theta_dot);
      double immersion = 0;
      if (pose.drive) {
        const double e = oar.blade_entry_fraction;
        immersion = SmoothStep5(pose.drive_progress / e) * SmoothStep5((1 - pose.drive_progress) / e);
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
      os.blade_loss_W = -2 * f.force_N.dot(v);
      os.angle_of_attack_deg = f.angle_of_attack_rad * 180 / M_PI;
    } else {
      os.handle_force_N = pose.drive ? peak_force_N_ * curve_.Shape(pose.drive_progress) : 0.0;
      blade_fx = os.handle_force_N * oar.inboard_m / oar.outboard_m * c;
    }
    os.power_W = 2 * os.handle_force_N * oar.inboard_m * theta_dot;
    os.propulsive_force_N = 2 * blade_fx;
    const double pin_fx = 2 * (blade_fx + os.handle_force_N * c);
    const double hands_fx = -2 * os.handle_force_N * c;
    os.hands_force_x_N = hands_fx;
    const Eigen::Vector2d pin(pin_x_m_[i], options_.mounting.handle_height_m);
    st.oar_wrench_body.force_N.x() += pin_fx + hands_fx;
    st.oar_wrench_body.moment_Nm += Cross2(pin, {pin_fx, 0.0}) + Cross2(pose.hands_m, {hands_fx, 0.0});
    st.oars.push_back(os);
  }
  return st;
}

}  // namespace rowflow
