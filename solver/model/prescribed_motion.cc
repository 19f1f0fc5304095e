#include "solver/model/prescribed_motion.h"

#include <fmt/format.h>

#include <cmath>

namespace rowflow {

bool PrescribedMotionOptions::IsValid(std::string* error) const {
  if (!(speed_m_s >= 0 && speed_m_s <= 30)) {
    *error = fmt::format("motion.speed_m_s = {} is out of range [0, 30]", speed_m_s);
    return false;
  }
  if (!(ramp_time_s >= 0)) {
    *error = fmt::format("motion.ramp_time_s = {} must be >= 0", ramp_time_s);
    return false;
  }
  if (!(sink_time_s >= 0)) {
    *error = fmt::format("motion.sink_time_s = {} must be >= 0", sink_time_s);
    return false;
  }
  if (!(heave_period_s > 0 && pitch_period_s > 0)) {
    *error = "motion.heave_period_s and motion.pitch_period_s must be > 0";
    return false;
  }
  if (!(std::abs(pitch_deg) + std::abs(pitch_amplitude_deg) <= 10)) {
    *error = fmt::format("|motion.pitch_deg| + |motion.pitch_amplitude_deg| = {} exceeds 10 deg",
                         std::abs(pitch_deg) + std::abs(pitch_amplitude_deg));
    return false;
  }
  return true;
}

PrescribedMotion::PrescribedMotion(const PrescribedMotionOptions& options) : options_(options) {}

double PrescribedMotion::SurgeSpeedAt(double t) const {
  const double tr = options_.ramp_time_s;
  if (tr <= 0 || t >= tr) return options_.speed_m_s;
  const double s = std::max(0.0, t / tr);
  return options_.speed_m_s * s * s * (3 - 2 * s);
}

HullPose PrescribedMotion::PoseAt(double t) const {
  const PrescribedMotionOptions& o = options_;
  // Distance: integral of the smoothstep ramp, U tr (s^3 - s^4 / 2), then U t.
  double x;
  const double tr = o.ramp_time_s;
  if (tr > 0 && t < tr) {
    const double s = std::max(0.0, t / tr);
    x = o.speed_m_s * tr * (s * s * s - 0.5 * s * s * s * s);
  } else {
    x = o.speed_m_s * (t - 0.5 * tr);
  }
  HullPose p;
  p.x_m = o.x0_m + x;
  p.y_m = o.y_m;
  double z = o.z_m;
  if (o.sink_time_s > 0 && t < o.sink_time_s) {
    const double s = std::max(0.0, t / o.sink_time_s);
    z = o.z_start_m + (o.z_m - o.z_start_m) * s * s * (3 - 2 * s);
  }
  p.z_m = z + o.heave_amplitude_m * std::sin(2 * M_PI * t / o.heave_period_s);
  p.pitch_rad = (o.pitch_deg + o.pitch_amplitude_deg * std::sin(2 * M_PI * t / o.pitch_period_s)) *
                M_PI / 180.0;
  return p;
}

}  // namespace rowflow
