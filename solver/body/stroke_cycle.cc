#include "solver/body/stroke_cycle.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace rowflow {

template <>
bool StrokeCycleOptionsT<double>::IsValid(std::string* error) const {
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

template class StrokeCycleT<double>;

}  // namespace rowflow
