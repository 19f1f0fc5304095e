#include "solver/flow/flow_options.h"

#include <fmt/format.h>

namespace rowflow {

namespace {
bool InRange(const char* key, double v, double lo, double hi, std::string* error) {
  if (v >= lo && v <= hi) return true;
  *error = fmt::format("flow.{} = {} is out of range [{}, {}]", key, v, lo, hi);
  return false;
}
bool ValidPressure(const std::string& v, std::string* error) {
  if (v == "hydrostatic" || v == "nonhydrostatic") return true;
  *error = fmt::format("flow.pressure = \"{}\" is not one of \"hydrostatic\", \"nonhydrostatic\"", v);
  return false;
}
bool ValidHull(const std::string& v, std::string* error) {
  if (v == "split" || v == "rigid_lid") return true;
  *error = fmt::format("flow.nonhydrostatic_hull = \"{}\" is not one of \"split\", \"rigid_lid\"", v);
  return false;
}
bool ValidSemiLagrangian(const std::string& v, std::string* error) {
  if (v == "smoothing" || v == "exact_at_rest" || v == "maccormack") return true;
  *error = fmt::format(
      "flow.semi_lagrangian = \"{}\" is not one of \"smoothing\", \"exact_at_rest\", \"maccormack\"", v);
  return false;
}
bool ValidExplicitFlux(const std::string& v, std::string* error) {
  if (v == "edge" || v == "advected") return true;
  *error = fmt::format("flow.explicit_flux_velocity = \"{}\" is not one of \"edge\", \"advected\"", v);
  return false;
}
}  // namespace

bool FlowOptions::IsValid(std::string* error) const {
  return InRange("gravity_m_s2", gravity_m_s2, 0.1, 100.0, error) &&
         InRange("density_kg_m3", density_kg_m3, 1.0, 1e5, error) &&
         InRange("depth_m", depth_m, 1e-3, 1e4, error) &&
         InRange("num_layers", num_layers, 1, 200, error) &&
         InRange("theta", theta, 0.5, 1.0, error) &&
         InRange("horizontal_viscosity_m2_s", horizontal_viscosity_m2_s, 0.0, 1e3, error) &&
         InRange("vertical_viscosity_m2_s", vertical_viscosity_m2_s, 0.0, 1e3, error) &&
         InRange("chezy_m05_s", chezy_m05_s, 0.0, 1e4, error) &&
         (chezy_m05_s == 0.0 || InRange("chezy_m05_s", chezy_m05_s, 1.0, 1e4, error)) &&
         InRange("chezy_regularization_m_s", chezy_regularization_m_s, 0.0, 1.0, error) &&
         InRange("backtrack_courant", backtrack_courant, 0.01, 10.0, error) &&
         InRange("max_backtrack_substeps", max_backtrack_substeps, 1, 10000, error) &&
         InRange("sponge_width_m", sponge_width_m, 0.0, 1e5, error) &&
         InRange("sponge_rate_per_s", sponge_rate_per_s, 0.0, 1e3, error) &&
         InRange("surface_iterations", surface_iterations, 1, 10, error) &&
         InRange("min_depth_m", min_depth_m, 1e-9, 1.0, error) &&
         ValidPressure(pressure, error) && ValidHull(nonhydrostatic_hull, error) &&
         ValidSemiLagrangian(semi_lagrangian, error) &&
         ValidExplicitFlux(explicit_flux_velocity, error) &&
         InRange("semi_lagrangian_defect_damping", semi_lagrangian_defect_damping, 0.0, 1.0, error) &&
         InRange("nonhydrostatic_tolerance", nonhydrostatic_tolerance, 1e-16, 1e-2, error) &&
         InRange("nonhydrostatic_max_iterations", nonhydrostatic_max_iterations, 1, 100000, error) &&
         InRange("nonhydrostatic_refactor_iterations", nonhydrostatic_refactor_iterations, 0, 100000, error) &&
         InRange("nonhydrostatic_refactor_contact_changes", nonhydrostatic_refactor_contact_changes, 0, 100000,
                 error);
}

}  // namespace rowflow
