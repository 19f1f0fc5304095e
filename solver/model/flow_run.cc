#include "solver/model/flow_run.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>


namespace rowflow {

std::string FlowRunSummary::BriefReport() const {
  const char* t = termination == Termination::kCompleted ? "completed"
                  : termination == Termination::kFailed  ? "FAILED"
                                                         : "not run";
  return fmt::format(
      "{}: {} steps to t = {:.4g} s in {:.3g} s wall; constraint iterations mean {:.2f} max {}, "
      "linear solves mean {:.2f} max {}, triangular solves mean {:.2f} max {}, factorizations "
      "mean {:.2f} max {}; volume error {:.2e} (relative){}",
      t, steps, simulated_time_s, wall_time_s, mean_iterations, max_iterations,
      mean_linear_solves, max_linear_solves, mean_triangular_solves, max_triangular_solves,
      mean_factorizations, max_factorizations, volume_error_relative,
      message.empty() ? "" : "; " + message);
}

namespace {

// The wave resistance over the run's last output.resistance.average_s, and
// the water's energy budget there (earth-frame velocities,
// HydrostaticStep::WaterEnergy_J): the hull's work R_w U dt = the change of
// the water's energy + what radiates and the sponge takes + the scheme's
// numerical dissipation (the remainder).
class ResistanceWindow {
 public:
  ResistanceWindow(const FlowCase& fc, int num_steps)
      : fc_(fc),
        first_step_(num_steps -
                    static_cast<int>(std::llround(fc.config().output.resistance_average_s /
                                                  fc.config().time.dt_s))) {}

  // Before step n (from t^n) is taken.
  void BeforeStep(int n, const FlowState& state) {
    if (n == first_step_)
      water_energy_start_J_ = fc_.step().WaterEnergy_J(state, fc_.FrameVelocity(n * dt()));
  }
  // After step n, with r_N the resistance at t^{n+1}.
  void AfterStep(int n, const FlowState& state, const FrameMotion& frame, double r_N) {
    if (n + 1 <= first_step_) return;
    const double t_new = (n + 1) * dt();
    // The hull's earth-frame speed over the step: its motion in the frame
    // plus the frame's.
    const double u_m_s = (fc_.PoseInFrame(t_new).x_m - fc_.PoseInFrame(n * dt()).x_m) / dt() +
                         0.5 * (frame.velocity_old_m_s.x() + frame.velocity_new_m_s.x());
    hull_work_J_ += r_N * u_m_s * dt();
    const HydrostaticStep::EnergySinks sinks = fc_.step().WaterEnergySinks(state, frame.velocity_new_m_s);
    radiated_J_ += sinks.boundary_W * dt();
    sponge_J_ += sinks.sponge_W * dt();
    sum_N_ += r_N;
    sq_sum_N2_ += r_N * r_N;
    ++samples_;
  }
  void Write(const FlowState& final_state, std::map<std::string, double>* out) const {
    if (samples_ == 0) return;
    const CaseConfig& cfg = fc_.config();
    const double mean_N = sum_N_ / samples_;
    const double var_N2 = std::max(0.0, sq_sum_N2_ / samples_ - mean_N * mean_N);
    // Parse time made sure that one of the two is known.
    const double area_m2 = cfg.output.resistance_reference_area_m2 > 0
                               ? cfg.output.resistance_reference_area_m2
                               : fc_.hull_shape()->DesignWettedArea_m2().value_or(0.0);
    const double u = cfg.motion.speed_m_s, g = cfg.flow.gravity_m_s2;
    const double length_m =
        fc_.hull_shape()->footprint_max_m().x() - fc_.hull_shape()->footprint_min_m().x();
    (*out)["wave_resistance_N"] = mean_N;
    (*out)["wave_resistance_std_N"] = std::sqrt(var_N2);
    (*out)["reference_area_m2"] = area_m2;
    (*out)["froude_number"] = u / std::sqrt(g * length_m);
    if (u > 0)
      (*out)["wave_resistance_coefficient"] = mean_N / (0.5 * cfg.flow.density_kg_m3 * u * u * area_m2);
    const double delta_water_J =
        fc_.step().WaterEnergy_J(final_state, fc_.FrameVelocity(final_state.time_s)) -
        water_energy_start_J_;
    const double remainder_J = hull_work_J_ - delta_water_J - radiated_J_ - sponge_J_;
    (*out)["energy_hull_work_J"] = hull_work_J_;
    (*out)["delta_energy_water_J"] = delta_water_J;
    (*out)["energy_radiated_J"] = radiated_J_;
    (*out)["energy_sponge_J"] = sponge_J_;
    (*out)["energy_numerical_dissipation_J"] = remainder_J;
    if (hull_work_J_ != 0) (*out)["numerical_dissipation_share"] = remainder_J / hull_work_J_;
  }

 private:
  double dt() const { return fc_.config().time.dt_s; }
  const FlowCase& fc_;
  const int first_step_;  // the first step whose end lies in the window
  double sum_N_ = 0, sq_sum_N2_ = 0;
  int samples_ = 0;
  double hull_work_J_ = 0, radiated_J_ = 0, sponge_J_ = 0, water_energy_start_J_ = 0;
};

// The wake half-angle at the end of the run (model/wake_angle.h).
void WakeAngleOutputs(const FlowCase& fc, const FlowState& state, FlowRunSummary* summary) {
  const CaseConfig& cfg = fc.config();
  FlowRunSummary& sum = *summary;
  auto& out = sum.outputs;
  const HullPose pose = fc.PoseInFrame(state.time_s);
  const double x_bow = pose.x_m + fc.hull_shape()->footprint_max_m().x();
  WakeAngleOptions wo;
  wo.y_min_m = cfg.output.wake_y_min_m;
  wo.y_max_m = cfg.output.wake_y_max_m;
  wo.lines = cfg.output.wake_lines;
  wo.threshold = cfg.output.wake_threshold;
  wo.method = cfg.output.wake_method == "crest" ? WakeAngleOptions::Method::kCrest
                                                : WakeAngleOptions::Method::kLobeCentroid;
  wo.sample_spacing_m = 0.25 * fc.mesh().mean_edge_length_m();
  CellFieldSampler sampler(fc.mesh(), fc.step().locator());
  sum.wake = MeasureWakeAngle(fc.mesh(), sampler, state.eta_m, x_bow, pose.y_m, wo);
  const double u = cfg.motion.speed_m_s;
  const double c = std::sqrt(cfg.flow.gravity_m_s2 * cfg.flow.depth_m);
  if (u > c) out["theory_wake_half_angle_deg"] = std::asin(c / u) * 180.0 / M_PI;
  if (sum.wake.ok) {
    out["wake_half_angle_deg"] = sum.wake.half_angle_deg;
    out["wake_fit_rms_m"] = sum.wake.fit_rms_m;
  }
  out["wake_crest_points"] = sum.wake.crest_points;
  if (!sum.wake.ok) sum.message += (sum.message.empty() ? "" : "; ") + sum.wake.message;
}

// The Kelvin pattern at the end of the run (model/kelvin_wake.h).
void KelvinWakeOutputs(const FlowCase& fc, const FlowState& state, FlowRunSummary* summary) {
  const CaseConfig& cfg = fc.config();
  FlowRunSummary& sum = *summary;
  auto& out = sum.outputs;
  // Distances from the bow; deep-water theory for the prescribed speed.
  const HullPose pose = fc.PoseInFrame(state.time_s);
  const double x_bow = pose.x_m + fc.hull_shape()->footprint_max_m().x();
  const CellFieldSampler sampler(fc.mesh(), fc.step().locator());
  sum.kelvin = MeasureKelvinWake(fc.mesh(), sampler, state.eta_m, x_bow, pose.y_m, cfg.output.kelvin);
  const double u = cfg.motion.speed_m_s, g = cfg.flow.gravity_m_s2;
  out["theory_kelvin_half_angle_deg"] = std::asin(1.0 / 3.0) * 180.0 / M_PI;
  out["theory_transverse_wavelength_m"] = 2.0 * M_PI * u * u / g;
  out["length_froude_number"] = u / std::sqrt(g * 2.0 * fc.hull_shape()->footprint_max_m().x());
  if (sum.kelvin.half_angle_deg > 0) {
    out["wake_half_angle_deg"] = sum.kelvin.half_angle_deg;
    out["wake_fit_rms_m"] = sum.kelvin.fit_rms_m;
  }
  if (sum.kelvin.transverse_wavelength_m > 0) out["transverse_wavelength_m"] = sum.kelvin.transverse_wavelength_m;
  out["kelvin_cusp_points"] = sum.kelvin.cusp_points;
  // The other cusp measure's angle too, so that a reader sees both.
  {
    KelvinWakeOptions other = cfg.output.kelvin;
    other.cusp = other.cusp == "outer_flank" ? "outermost_maximum" : "outer_flank";
    const KelvinWakeResult r = MeasureKelvinWake(fc.mesh(), sampler, state.eta_m, x_bow, pose.y_m, other);
    if (r.half_angle_deg > 0) out["wake_half_angle_" + other.cusp + "_deg"] = r.half_angle_deg;
  }
  out["transverse_zero_crossings"] = sum.kelvin.crossings;
  if (!sum.kelvin.ok) sum.message += (sum.message.empty() ? "" : "; ") + sum.kelvin.message;
}

}  // namespace

FlowRunSummary RunFlowCase(FlowCase& fc, const StepObserver& observer, FlowState* final_state) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  FlowRunSummary sum;
  sum.message.clear();
  const CaseConfig& cfg = fc.config();
  const double dt = cfg.time.dt_s;
  const int num_steps = static_cast<int>(std::llround(cfg.time.end_time_s / dt));
  HullSamples hull;
  FlowState state = fc.InitialState(&hull);
  sum.initial_volume_m3 = fc.step().WaterVolume_m3(state);
  double iter_sum = 0, solve_sum = 0, tri_sum = 0, fact_sum = 0;
  StepDiagnostics diag;
  // Wave resistance, every step while output.resistance asks for it.
  const bool resistance = cfg.output.resistance && fc.has_hull();
  ResistanceWindow window(fc, num_steps);
  // The split correction's largest rise of a pressed column (flow/
  // nonhydrostatic_correction.h), m: the next step's constraint undoes it.
  double max_hull_surface_rise_m = 0, rise_sum_m = 0;
  for (int n = 0; n < num_steps; ++n) {
    const double t_new = (n + 1) * dt;
    if (resistance) window.BeforeStep(n, state);
    fc.SampleHullAt(t_new, &hull);
    FrameMotion frame;
    frame.velocity_old_m_s = fc.FrameVelocity(n * dt);
    frame.velocity_new_m_s = fc.FrameVelocity(t_new);
    Eigen::VectorXd guess;
    if (fc.has_hull()) fc.PredictHead(state, hull, n * dt, t_new, &guess);
    if (!fc.step().Advance(dt, fc.has_hull() ? &hull : nullptr, frame, &state, &diag,
                           fc.has_hull() ? &guess : nullptr)) {
      sum.termination = FlowRunSummary::Termination::kFailed;
      sum.message = fmt::format("step {} (t = {:.6g} s): {}", n + 1, t_new, diag.message);
      break;
    }
    state.time_s = t_new;  // exact multiple of dt, no accumulated round-off
    ++sum.steps;
    iter_sum += diag.contact.iterations;
    solve_sum += diag.contact.linear_solves;
    tri_sum += diag.contact.triangular_solves;
    fact_sum += diag.contact.factorizations;
    sum.max_triangular_solves = std::max(sum.max_triangular_solves, diag.contact.triangular_solves);
    sum.max_factorizations = std::max(sum.max_factorizations, diag.contact.factorizations);
    sum.max_iterations = std::max(sum.max_iterations, diag.contact.iterations);
    sum.max_linear_solves = std::max(sum.max_linear_solves, diag.contact.linear_solves);
    sum.max_residual_m3 = std::max(sum.max_residual_m3, diag.contact.residual_m3);
    sum.boundary_outflow_m3 += diag.boundary_outflow_m3;
    max_hull_surface_rise_m =
        std::max(max_hull_surface_rise_m, diag.nonhydrostatic.max_hull_surface_rise_m);
    rise_sum_m += diag.nonhydrostatic.max_hull_surface_rise_m;
    std::optional<double> resistance_N;
    if (resistance) {
      resistance_N = -fc.Loads(hull, state, t_new).force_N.x();
      window.AfterStep(n, state, frame, *resistance_N);
    }
    if (observer) {
      StepRecord rec;
      rec.step = n + 1;
      rec.num_steps = num_steps;
      rec.time_s = t_new;
      rec.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
      rec.state = &state;
      rec.hull = &hull;
      rec.diagnostics = &diag;
      rec.wave_resistance_N = resistance_N;
      observer(rec);
    }
  }
  if (sum.termination == FlowRunSummary::Termination::kNotRun)
    sum.termination = FlowRunSummary::Termination::kCompleted;
  sum.simulated_time_s = state.time_s;
  sum.final_volume_m3 = fc.step().WaterVolume_m3(state);
  sum.volume_error_relative =
      std::abs(sum.final_volume_m3 - sum.initial_volume_m3 + sum.boundary_outflow_m3) /
      sum.initial_volume_m3;
  if (sum.steps > 0) {
    sum.mean_iterations = iter_sum / sum.steps;
    sum.mean_linear_solves = solve_sum / sum.steps;
    sum.mean_triangular_solves = tri_sum / sum.steps;
    sum.mean_factorizations = fact_sum / sum.steps;
  }

  // Named outputs.
  auto& out = sum.outputs;
  out["max_abs_eta_m"] = state.eta_m.cwiseAbs().maxCoeff();
  out["volume_error_relative"] = sum.volume_error_relative;
  if (fc.has_hull()) {
    const HullLoads loads = fc.Loads(hull, state, state.time_s);
    out["hull_force_x_N"] = loads.force_N.x();
    out["hull_force_z_N"] = loads.force_N.z();
    out["hull_pitch_moment_Nm"] = loads.pitch_moment_Nm;
    out["hull_displaced_volume_m3"] = loads.displaced_volume_m3;
    out["hull_wetted_plan_area_m2"] = loads.wetted_plan_area_m2;
  }
  if (cfg.flow.pressure == "nonhydrostatic" && fc.has_hull() && sum.steps > 0) {
    out["nonhydrostatic_max_hull_surface_rise_m"] = max_hull_surface_rise_m;
    out["nonhydrostatic_mean_hull_surface_rise_m"] = rise_sum_m / sum.steps;
  }
  if (resistance) window.Write(state, &out);
  if (cfg.output.wake_angle && fc.has_hull()) WakeAngleOutputs(fc, state, &sum);
  if (cfg.output.kelvin_wake && fc.has_hull()) KelvinWakeOutputs(fc, state, &sum);
  sum.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  if (final_state) *final_state = std::move(state);
  return sum;
}

}  // namespace rowflow
