#include "solver/hull/hull_hydrostatics.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace rowflow {

namespace {

constexpr int kMaxNewtonIterations = 50;
constexpr int kMaxStepHalvings = 30;
// On the residual scaled by the weight (force) and weight x footprint length
// (moment); the smoothed column sums make Newton converge quadratically.
constexpr double kResidualTolerance = 1e-11;

bool InRange(const char* key, int value, int lo, int hi, std::string* error) {
  if (value >= lo && value <= hi) return true;
  *error = fmt::format("hydrostatics.{} = {} is out of range [{}, {}]", key, value, lo, hi);
  return false;
}

void RequirePositive(const char* key, double value) {
  if (!(value > 0.0 && std::isfinite(value)))
    throw std::invalid_argument(
        fmt::format("hydrostatic equilibrium: {} = {} must be positive and finite", key, value));
}

}  // namespace

bool HullHydrostatics::Options::IsValid(std::string* error) const {
  return InRange("columns_along_x", columns_along_x, 2, 100000, error) &&
         InRange("columns_along_y", columns_along_y, 2, 100000, error);
}

HullHydrostatics::HullHydrostatics(const HullShape& shape, const Options& options)
    : shape_name_(shape.name()) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument(error);
  const Eigen::Vector2d lo = shape.footprint_min_m(), hi = shape.footprint_max_m();
  min_x_b_m_ = lo.x();
  max_x_b_m_ = hi.x();
  const double dx_m = (hi.x() - lo.x()) / options.columns_along_x;
  const double dy_m = (hi.y() - lo.y()) / options.columns_along_y;
  for (int i = 0; i < options.columns_along_x; ++i) {
    const size_t strip_start = columns_.size();
    for (int k = 0; k < options.columns_along_y; ++k) {
      const double x = lo.x() + (i + 0.5) * dx_m, y = lo.y() + (k + 0.5) * dy_m;
      Eigen::Vector2d gradient;
      const double r = shape.Depth(x, y, &gradient);
      if (r < 0.0) {
        // The skin's rise across the column from its corners (outside the
        // footprint the depth is 0): a along x, b along y. The smoothing
        // width is a quarter of what would match the spread of a linearly
        // varying depth, sqrt(7 (a^2 + b^2) / 12): measured on the
        // semi-ellipsoid, the full width adds a volume bias of 3e-4 at
        // 800 x 64 columns, a quarter keeps it at the midpoint rule's level
        // (3e-5), and either makes the sums C3 in the pose.
        auto depth = [&](double xx, double yy) { return shape.Depth(xx, yy, nullptr); };
        const double hx = 0.5 * dx_m, hy = 0.5 * dy_m;
        const double pp = depth(x + hx, y + hy), mp = depth(x - hx, y + hy),
                     pm = depth(x + hx, y - hy), mm = depth(x - hx, y - hy);
        const double a = 0.5 * ((pp - mp) + (pm - mm)), b = 0.5 * ((pp - pm) + (mp - mm));
        const double eps = 0.25 * std::sqrt(7.0 * (a * a + b * b) / 12.0);
        columns_.push_back({x, y, r, dx_m * dy_m, std::sqrt(1.0 + gradient.squaredNorm()), eps,
                            false, dx_m});
      }
    }
    size_t deepest = strip_start;
    for (size_t c = strip_start; c < columns_.size(); ++c)
      if (columns_[c].r_hat_m < columns_[deepest].r_hat_m) deepest = c;
    if (deepest < columns_.size()) columns_[deepest].keel = true;
  }
  if (columns_.empty())
    throw std::invalid_argument(fmt::format(
        "hydrostatics of '{}': no column centre of the {} x {} grid lies inside the footprint",
        shape_name_, options.columns_along_x, options.columns_along_y));
}

HydrostaticState HullHydrostatics::Evaluate(const HullPose& pose, double density_kg_m3,
                                            double gravity_m_s2) const {
  // Sums over the columns: w R, w R x, w f, w f x, w f x^2, w f slope, with
  // R the smoothed water depth and f its slope (the wet fraction).
  double volume_m3 = 0, volume_moment_m4 = 0, area_m2 = 0, first_m3 = 0, second_m4 = 0,
         wetted_m2 = 0, waterline_m = 0;
  for (const Column& c : columns_) {
    const double d = -(pose.z_m + c.x_b_m * pose.pitch_rad) - c.r_hat_m;
    const double eps = c.smoothing_m;
    if (d <= -eps) continue;
    double depth_m = d, f = 1.0;
    if (d < eps) {
      // rho(t) = 2 (5/2 u^4 - 3 u^5 + u^6), u = (t + 1) / 2; rho' = S5(u).
      const double u = 0.5 * (d / eps + 1.0);
      depth_m = 2.0 * eps * u * u * u * u * (2.5 + u * (-3.0 + u));
      f = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
    }
    const double w = c.plan_area_m2;
    volume_m3 += w * depth_m;
    volume_moment_m4 += w * depth_m * c.x_b_m;
    area_m2 += w * f;
    first_m3 += w * f * c.x_b_m;
    second_m4 += w * f * c.x_b_m * c.x_b_m;
    wetted_m2 += w * f * c.slope_factor;
    if (c.keel) waterline_m += c.strip_dx_m * f;
  }
  const double rho_g = density_kg_m3 * gravity_m_s2;
  HydrostaticState s;
  s.displaced_volume_m3 = volume_m3;
  s.heave_force_N = rho_g * volume_m3;
  s.pitch_moment_Nm = rho_g * volume_moment_m4;
  s.waterplane_area_m2 = area_m2;
  s.dforce_dz_N_per_m = -rho_g * area_m2;
  s.dforce_dpitch_N_per_rad = -rho_g * first_m3;
  s.dmoment_dz_N = -rho_g * first_m3;
  s.dmoment_dpitch_Nm_per_rad = -rho_g * second_m4;
  s.wetted_area_m2 = wetted_m2;
  s.waterline_length_m = waterline_m;
  if (volume_m3 > 0.0) s.center_of_buoyancy_x_m = volume_moment_m4 / volume_m3;
  return s;
}

HydrostaticEquilibrium HullHydrostatics::FindEquilibrium(double mass_kg,
                                                         double center_of_mass_x_b_m,
                                                         double density_kg_m3,
                                                         double gravity_m_s2) const {
  RequirePositive("mass_kg", mass_kg);
  RequirePositive("density_kg_m3", density_kg_m3);
  RequirePositive("gravity_m_s2", gravity_m_s2);
  if (!std::isfinite(center_of_mass_x_b_m))
    throw std::invalid_argument(fmt::format(
        "hydrostatic equilibrium: center_of_mass_x_b_m = {} must be finite", center_of_mass_x_b_m));

  HydrostaticEquilibrium result;
  const double weight_N = mass_kg * gravity_m_s2;
  const double length_m = max_x_b_m_ - min_x_b_m_;
  HullPose pose;  // deck plane level at the water: the largest upright displacement
  HydrostaticState state = Evaluate(pose, density_kg_m3, gravity_m_s2);
  if (state.heave_force_N < weight_N) {
    result.termination = HydrostaticEquilibrium::Termination::kCannotFloat;
    result.message = fmt::format(
        "hull '{}' cannot float {} kg: level with its deck plane at the water it displaces "
        "{:.5g} m^3, i.e. {:.5g} kg at density {} kg/m^3",
        shape_name_, mass_kg, state.displaced_volume_m3, state.displaced_volume_m3 * density_kg_m3,
        density_kg_m3);
    return result;
  }
  if (!(center_of_mass_x_b_m > min_x_b_m_ && center_of_mass_x_b_m < max_x_b_m_)) {
    result.termination = HydrostaticEquilibrium::Termination::kCannotFloat;
    result.message = fmt::format(
        "hull '{}' cannot balance a centre of mass at x_b = {} m: the centre of buoyancy stays "
        "within the footprint, x_b in ({}, {}) m",
        shape_name_, center_of_mass_x_b_m, min_x_b_m_, max_x_b_m_);
    return result;
  }

  const auto residual = [&](const HydrostaticState& s) {
    return Eigen::Vector2d(s.heave_force_N - weight_N,
                           s.pitch_moment_Nm - weight_N * center_of_mass_x_b_m);
  };
  const auto scaled_norm = [&](const Eigen::Vector2d& r) {
    return std::hypot(r.x() / weight_N, r.y() / (weight_N * length_m));
  };
  Eigen::Vector2d r = residual(state);
  double norm = scaled_norm(r);
  while (norm > kResidualTolerance) {
    if (result.newton_iterations == kMaxNewtonIterations) {
      result.termination = HydrostaticEquilibrium::Termination::kNoConvergence;
      result.message = fmt::format(
          "hull '{}', {} kg at x_b = {} m: no equilibrium after {} Newton iterations (scaled "
          "residual {:.3g} at Z = {} m, phi = {} rad)",
          shape_name_, mass_kg, center_of_mass_x_b_m, kMaxNewtonIterations, norm, pose.z_m,
          pose.pitch_rad);
      return result;
    }
    ++result.newton_iterations;
    // J = -rho g [[A, S1], [S1, S2]]: det = (rho g)^2 (A S2 - S1^2) > 0
    // while the waterplane has extent along x.
    const double a = state.dforce_dz_N_per_m, b = state.dforce_dpitch_N_per_rad;
    const double c = state.dmoment_dz_N, d = state.dmoment_dpitch_Nm_per_rad;
    const double det = a * d - b * c;
    if (!(det > 0.0)) {
      result.termination = HydrostaticEquilibrium::Termination::kNoConvergence;
      result.message = fmt::format(
          "hull '{}', {} kg at x_b = {} m: singular hydrostatic stiffness at Z = {} m, phi = {} "
          "rad (waterplane area {} m^2)",
          shape_name_, mass_kg, center_of_mass_x_b_m, pose.z_m, pose.pitch_rad,
          state.waterplane_area_m2);
      return result;
    }
    const double step_z_m = -(d * r.x() - b * r.y()) / det;
    const double step_pitch_rad = -(a * r.y() - c * r.x()) / det;
    // Backtracking: halve the step until the scaled residual decreases.
    double fraction = 1.0;
    for (int halving = 0;; ++halving) {
      HullPose trial = pose;
      trial.z_m += fraction * step_z_m;
      trial.pitch_rad += fraction * step_pitch_rad;
      const HydrostaticState trial_state = Evaluate(trial, density_kg_m3, gravity_m_s2);
      const Eigen::Vector2d trial_r = residual(trial_state);
      const double trial_norm = scaled_norm(trial_r);
      if (trial_norm < (1.0 - 1e-4 * fraction) * norm) {
        pose = trial;
        state = trial_state;
        r = trial_r;
        norm = trial_norm;
        break;
      }
      if (halving == kMaxStepHalvings) {
        result.termination = HydrostaticEquilibrium::Termination::kNoConvergence;
        result.message = fmt::format(
            "hull '{}', {} kg at x_b = {} m: the Newton step does not reduce the residual "
            "{:.3g} at Z = {} m, phi = {} rad",
            shape_name_, mass_kg, center_of_mass_x_b_m, norm, pose.z_m, pose.pitch_rad);
        return result;
      }
      fraction *= 0.5;
    }
  }

  result.deck_height_m = pose.z_m;
  result.pitch_rad = pose.pitch_rad;
  result.state = state;
  const double bow_deck_m = pose.z_m + max_x_b_m_ * pose.pitch_rad;
  const double stern_deck_m = pose.z_m + min_x_b_m_ * pose.pitch_rad;
  if (bow_deck_m < 0.0 || stern_deck_m < 0.0) {
    result.termination = HydrostaticEquilibrium::Termination::kCannotFloat;
    result.message = fmt::format(
        "hull '{}', {} kg at x_b = {} m: balance (Z = {:.4f} m, phi = {:.4g} rad) puts the deck "
        "plane {:.4f} m under water at the {}",
        shape_name_, mass_kg, center_of_mass_x_b_m, pose.z_m, pose.pitch_rad,
        -std::min(bow_deck_m, stern_deck_m), bow_deck_m < stern_deck_m ? "bow" : "stern");
    return result;
  }
  result.termination = HydrostaticEquilibrium::Termination::kConverged;
  result.message = fmt::format("converged in {} Newton iterations: Z = {:.6f} m, phi = {:.6g} rad",
                               result.newton_iterations, pose.z_m, pose.pitch_rad);
  return result;
}

}  // namespace rowflow
