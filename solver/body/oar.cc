#include "solver/body/oar.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "solver/body/stroke_cycle.h"

namespace rowflow {

bool OarOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    *error = m;
    return false;
  };
  if (!(inboard_m >= 0.5 && inboard_m <= 1.5))
    return fail(fmt::format("oars.inboard_m = {}: allowed [0.5, 1.5]", inboard_m));
  if (!(outboard_m >= 1.0 && outboard_m <= 3.0))
    return fail(fmt::format("oars.outboard_m = {}: allowed [1, 3]", outboard_m));
  if (!(catch_angle_deg >= -80 && catch_angle_deg <= -20))
    return fail(fmt::format("oars.catch_angle_deg = {}: allowed [-80, -20]", catch_angle_deg));
  if (!(peak_handle_force_N >= 0 && peak_handle_force_N <= 3000))
    return fail(fmt::format("oars.peak_handle_force_N = {}: allowed [0, 3000]", peak_handle_force_N));
  if (!(target_power_W >= 0 && target_power_W <= 3000))
    return fail(fmt::format("oars.target_power_W = {}: allowed [0, 3000] (0: use the peak force)",
                            target_power_W));
  if (!(force_peak_fraction >= 0.2 && force_peak_fraction <= 0.7))
    return fail(fmt::format("oars.force_peak_fraction = {}: allowed [0.2, 0.7]", force_peak_fraction));
  if (model != "prescribed" && model != "blade" && model != "dynamic")
    return fail(fmt::format(
        "oars.model = \"{}\": allowed \"prescribed\", \"blade\", \"dynamic\"", model));
  if (rig != "scull" && rig != "sweep")
    return fail(fmt::format("oars.rig = \"{}\": allowed \"scull\", \"sweep\"", rig));
  if (model == "dynamic") {
    if (!(catch_time_s > 0 && catch_time_s <= 0.3))
      return fail(fmt::format("oars.catch_time_s = {}: allowed (0, 0.3]", catch_time_s));
    if (!(recovery_blend_fraction > 0 && recovery_blend_fraction <= 1))
      return fail(fmt::format("oars.recovery_blend_fraction = {}: allowed (0, 1]",
                              recovery_blend_fraction));
    if (!(max_drive_fraction >= 0.3 && max_drive_fraction <= 0.9))
      return fail(fmt::format("oars.max_drive_fraction = {}: allowed [0.3, 0.9]",
                              max_drive_fraction));
  }
  if (model == "blade" || model == "dynamic") {
    if (model == "blade" && target_power_W > 0)
      return fail("oars.target_power_W needs oars.model = \"prescribed\" or \"dynamic\": with "
                  "the blade model the power follows from the kinematics and the boat speed");
    if (!(blade.area_m2 > 0 && blade.area_m2 <= 0.3))
      return fail(fmt::format("oars.blade_area_m2 = {}: allowed (0, 0.3]", blade.area_m2));
    if (!(blade.lift_coefficient >= 0 && blade.lift_coefficient <= 3))
      return fail(fmt::format("oars.blade_lift_coefficient = {}: allowed [0, 3]",
                              blade.lift_coefficient));
    if (!(blade.drag_coefficient > 0 && blade.drag_coefficient <= 4))
      return fail(fmt::format("oars.blade_drag_coefficient = {}: allowed (0, 4]",
                              blade.drag_coefficient));
    if (!(blade_gate_speed_m_s >= 0 && blade_gate_speed_m_s <= 5))
      return fail(fmt::format("oars.blade_gate_speed_m_s = {}: allowed [0, 5]", blade_gate_speed_m_s));
    if (!(blade_entry_fraction > 0 && blade_entry_fraction <= 0.4))
      return fail(fmt::format("oars.blade_entry_fraction = {}: allowed (0, 0.4]",
                              blade_entry_fraction));
  }
  return true;
}

HandleForceCurve::HandleForceCurve(const std::string& source, double peak_fraction)
    : source_(source), exponent_(std::log(0.5) / std::log(peak_fraction)) {
  if (source == "builtin") return;
  std::ifstream in(source);
  if (!in) throw std::invalid_argument("oars.force_curve: cannot open '" + source + "'");
  std::string line;
  std::getline(in, line);
  if (line.rfind("drive_progress,handle_force_N", 0) != 0)
    throw std::invalid_argument(fmt::format(
        "{}:1: header must be 'drive_progress,handle_force_N', found '{}'", source, line));
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::istringstream ss(line);
    double p, f;
    char comma;
    if (!(ss >> p >> comma >> f) || comma != ',')
      throw std::invalid_argument(fmt::format("{}:{}: expected two numbers, found '{}'", source,
                                              line_no, line));
    if (!(p >= 0 && p <= 1) || (!progress_.empty() && p <= progress_.back()))
      throw std::invalid_argument(fmt::format(
          "{}:{}: drive_progress = {} must increase within [0, 1]", source, line_no, p));
    if (!(f >= 0)) throw std::invalid_argument(fmt::format(
        "{}:{}: handle_force_N = {} must be >= 0", source, line_no, f));
    progress_.push_back(p);
    shape_.push_back(f);
  }
  if (progress_.size() < 3)
    throw std::invalid_argument(source + ": a force curve needs at least 3 samples");
  const double peak = *std::max_element(shape_.begin(), shape_.end());
  if (!(peak > 0)) throw std::invalid_argument(source + ": the force curve is zero everywhere");
  for (double& s : shape_) s /= peak;
}

}  // namespace rowflow
