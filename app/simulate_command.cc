#include "app/simulate_command.h"

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "solver/io/atomic_file.h"
#include "solver/io/config_reader.h"
#include "solver/model/case_outputs.h"
#include "solver/model/flow_run.h"
#include "solver/model/parameter_registry.h"
#include "solver/model/scull_checkpoint.h"
#include "solver/model/scull_outputs.h"
#include "solver/io/memory_use.h"

namespace rowflow::app {

namespace {

// A scull case: the hull is a free body with a crew (model/scull_run.h).
int RunScullCase(const SimulateArgs& args, ScullModel& model, const std::string& case_text,
                 const ScullState* initial) {
  const CaseConfig& cfg = model.config();
  const ScullConfig& sc = model.scull();
  if (!args.quiet) {
    fmt::print("rowflow simulate: scull case '{}' from {}\n", cfg.name, args.case_path);
    fmt::print("  mode {}, coupling {}, frame {}, dt {:.5g} s, up to {:.4g} s\n", sc.mode,
               sc.coupling, cfg.frame, cfg.time.dt_s, cfg.time.end_time_s);
    fmt::print("  boat {} kg + crew {} kg ({} rowers) = {:.1f} kg; hull {} ; equilibrium deck "
               "height {:.4f} m, pitch {:.3f} deg\n",
               sc.boat.mass_kg, model.crew().total_mass_kg(), model.crew().num_rowers(),
               model.total_mass_kg(), cfg.hull.shape, model.equilibrium().deck_height_m,
               model.equilibrium().pitch_rad * 180 / M_PI);
    if (model.crew().num_rowers() > 0 && sc.crew.oars.model == "blade")
      fmt::print("  stroke {} spm, blade model ({} m^2 per blade)\n", sc.crew.stroke.stroke_rate_spm,
                 sc.crew.oars.blade.area_m2);
    else if (model.crew().num_rowers() > 0)
      fmt::print("  stroke {} spm, peak handle force {:.1f} N per oar\n",
                 sc.crew.stroke.stroke_rate_spm, model.crew().peak_handle_force_N());
    if (model.has_flow())
      fmt::print("  mesh: {} triangles, depth {} m\n", model.flow_case()->mesh().num_cells(),
                 cfg.flow.depth_m);
    for (const std::string& set : args.sets) fmt::print("  parameter {}\n", set);
    if (initial)
      fmt::print("  restart from {} (step {}, t = {:.6g} s)\n", args.restart_path, initial->step,
                 initial->time_s);
    fmt::print("  output: {}\n", args.out_dir);
    std::fflush(stdout);
  }
  const std::filesystem::path dir(args.out_dir);
  std::filesystem::create_directories(dir);
  io::WriteFileAtomically(dir / "case.toml", RerunnableCaseToml(case_text, cfg, dir));
  double next_report_s = 2.0;
  auto observer = [&](const ScullProgress& p, const ScullState& s) {
    if (args.quiet || !(p.wall_time_s >= next_report_s || p.step == p.max_steps)) return;
    fmt::print("  step {:6d}/{}  t = {:8.3f} s  wall {:7.1f} s  strokes {}  speed {:.3f} m/s  "
               "heave {:.4f} m  pitch {:.3f} deg  constraint it {}  {}\n",
               p.step, p.max_steps, p.time_s, p.wall_time_s, p.strokes, p.speed_m_s, s.q[1],
               s.q[2] * 180 / M_PI, p.contact_iterations, io::MemoryUseText());
    std::fflush(stdout);
    next_report_s = p.wall_time_s + 2.0;
  };
  ScullState final_state;
  const ScullRunSummary summary = RunScull(model, observer, &final_state, initial);
  WriteScullOutputs(dir, model, summary);
  if (!args.checkpoint_out_path.empty() && summary.ok()) {
    WriteScullCheckpoint(args.checkpoint_out_path, model, final_state);
    if (!args.quiet)
      fmt::print("wrote checkpoint {} (step {}, t = {:.6g} s)\n", args.checkpoint_out_path,
                 final_state.step, final_state.time_s);
  }
  if (!args.quiet) {
    fmt::print("{}\n", summary.BriefReport());
    for (const auto& [k, v] : summary.outputs) fmt::print("  outputs.{} = {:.6g}\n", k, v);
    fmt::print("wrote {}\n", (dir / "summary.json").string());
  }
  return summary.ok() ? 0 : 1;
}

}  // namespace

int RunSimulate(const SimulateArgs& args) {
  // 1. Validate everything before writing anything.
  std::unique_ptr<FlowCase> fc;
  std::unique_ptr<ScullModel> scull;
  std::string case_text;
  std::optional<ScullState> initial;
  try {
    CaseConfig config = ReadCaseConfig(args.case_path, &case_text);
    const bool scull_only = !args.sets.empty() || !args.restart_path.empty() ||
                            !args.checkpoint_out_path.empty();
    if (scull_only && !config.scull)
      throw std::invalid_argument(
          "--set, --restart and --checkpoint-out need a scull case (a case with [boat])");
    if (!args.sets.empty()) {
      std::vector<std::string> names;
      config = ApplyParameterAssignments(config, args.sets, &names);
      case_text = CaseTomlWithParameters(case_text, args.case_path, ParameterRegistry(config),
                                         config, names);
    }
    if (config.scull) scull = std::make_unique<ScullModel>(config);
    else fc = std::make_unique<FlowCase>(config);
    if (!args.restart_path.empty()) initial = ReadScullCheckpoint(args.restart_path, *scull);
  } catch (const std::exception& e) {
    fmt::print(stderr, "rowflow simulate: {}\n", e.what());
    fmt::print(stderr, "rowflow simulate: nothing was written\n");
    return 2;
  }
  if (scull) return RunScullCase(args, *scull, case_text, initial ? &*initial : nullptr);
  const CaseConfig& cfg = fc->config();
  const Mesh& mesh = fc->mesh();
  if (!args.quiet) {
    fmt::print("rowflow simulate: case '{}' from {}\n", cfg.name, args.case_path);
    fmt::print("  mesh: {} triangles, {} edges, mean edge {:.4g} m\n", mesh.num_cells(),
               mesh.num_edges(), mesh.mean_edge_length_m());
    fmt::print("  flow: depth {} m, {} layer(s), theta {}, dt {} s, end {} s, frame {}\n",
               cfg.flow.depth_m, cfg.flow.num_layers, cfg.flow.theta, cfg.time.dt_s,
               cfg.time.end_time_s, cfg.frame);
    fmt::print("  hull: {}, contact solver {}, subgrid {}x{}\n",
               cfg.hull.enabled ? cfg.hull.shape : "none", cfg.contact.type,
               cfg.hull.subgrid_refinement, cfg.hull.subgrid_refinement);
    fmt::print("  output: {}\n", args.out_dir);
    std::fflush(stdout);
  }

  // 2. Run, with progress every 2 s of wall time.
  const std::filesystem::path dir(args.out_dir);
  CaseOutputWriter writer(*fc, dir);
  io::WriteFileAtomically(dir / "case.toml", RerunnableCaseToml(case_text, cfg, dir));
  double next_report_s = 2.0;
  auto observer = [&](const StepRecord& r) {
    writer.OnStep(r);
    if (args.quiet) return;
    if (r.wall_time_s >= next_report_s || r.step == r.num_steps) {
      fmt::print("  step {:6d}/{}  t = {:8.3f} s  wall {:7.1f} s  constraint it {} (solves {})  "
                 "max|eta| {:.4f} m  {}\n",
                 r.step, r.num_steps, r.time_s, r.wall_time_s, r.diagnostics->contact.iterations,
                 r.diagnostics->contact.linear_solves, r.state->eta_m.cwiseAbs().maxCoeff(),
                 io::MemoryUseText());
      std::fflush(stdout);
      next_report_s = r.wall_time_s + 2.0;
    }
  };
  FlowState final_state;
  const FlowRunSummary summary = RunFlowCase(*fc, observer, &final_state);
  writer.Finish(final_state, summary);
  if (!args.quiet) {
    fmt::print("{}\n", summary.BriefReport());
    for (const auto& [k, v] : summary.outputs) fmt::print("  outputs.{} = {:.6g}\n", k, v);
    fmt::print("wrote {}\n", (dir / "summary.json").string());
  }
  return summary.termination == FlowRunSummary::Termination::kCompleted ? 0 : 1;
}

int RunParameters(const ParametersArgs& args) {
  try {
    const CaseConfig config = ReadCaseConfig(args.case_path);
    const ParameterRegistry registry(config);
    if (args.json) {
      nlohmann::json j = nlohmann::json::array();
      for (const ParameterInfo& p : registry.entries())
        j.push_back({{"name", p.name}, {"unit", p.unit}, {"value", p.get(config)},
                     {"lower", p.lower}, {"upper", p.upper}, {"description", p.description}});
      fmt::print("{}\n", j.dump(2));
      return 0;
    }
    fmt::print("{:<32} {:>8} {:>12} {:>12} {:>12}  {}\n", "parameter", "unit", "value", "lower",
               "upper", "meaning");
    for (const ParameterInfo& p : registry.entries())
      fmt::print("{:<32} {:>8} {:>12.6g} {:>12.6g} {:>12.6g}  {}\n", p.name, p.unit, p.get(config),
                 p.lower, p.upper, p.description);
    return 0;
  } catch (const std::exception& e) {
    fmt::print(stderr, "rowflow parameters: {}\n", e.what());
    return 2;
  }
}

}  // namespace rowflow::app
