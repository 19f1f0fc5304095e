#include "app/gradient_command.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>

#include "adjoint/finite_difference.h"
#include "solver/io/atomic_file.h"

namespace rowflow::app {

int RunGradient(const GradientArgs& args) {
  std::unique_ptr<ForwardModel> model;
  std::vector<int> indices;
  adjoint::Objective objective;
  adjoint::FiniteDifferenceOptions options;
  try {
    if (args.method != "fd")
      throw std::invalid_argument(fmt::format(
          "--method {}: only \"fd\" exists yet (the tangent and adjoint sweeps are issue 4's "
          "next steps)",
          args.method));
    if (args.check)
      throw std::invalid_argument("--check compares tangent, adjoint and fd: not available until "
                                  "the tangent and adjoint sweeps exist");
    CaseConfig config = ReadCaseConfig(args.case_path);
    if (!config.scull) throw std::invalid_argument("the case has no [boat]: not a scull case");
    config = ApplyParameterAssignments(config, args.sets);
    model = std::make_unique<ForwardModel>(config);
    for (const std::string& name : args.parameters) indices.push_back(model->parameters().IndexOf(name));
    objective = adjoint::Objective::Parse(args.objective);
    options.relative_step = args.relative_step;
    options.fixed_strokes = args.strokes;
    options.threads = args.threads;
    std::string error;
    if (!options.IsValid(&error)) throw std::invalid_argument(error);
  } catch (const std::exception& e) {
    fmt::print(stderr, "rowflow gradient: {}\nrowflow gradient: nothing was written\n", e.what());
    return 2;
  }
  const int n = indices.empty() ? model->parameters().size() : static_cast<int>(indices.size());
  if (!args.quiet) {
    fmt::print("rowflow gradient: {} of '{}' ({}) by central differences, {} parameter(s), {} "
               "evaluation(s) on {} thread(s), relative step {}\n",
               args.case_path, objective.text(), objective.unit(), n, 2 * n + 1, args.threads,
               args.relative_step);
    std::fflush(stdout);
  }
  const adjoint::GradientResult g = adjoint::FiniteDifferenceGradient(
      *model, objective, indices, options, [&](const std::string& line) {
        if (args.quiet) return;
        fmt::print("{}\n", line);
        std::fflush(stdout);
      });
  if (g.objective_invalid) {
    fmt::print(stderr, "rowflow gradient: {}\nrowflow gradient: nothing was written\n", g.message);
    return 2;
  }
  nlohmann::json j;
  j["case"] = model->base().name;
  j["case_path"] = args.case_path;
  j["objective"] = objective.text();
  j["objective_unit"] = g.objective_unit;
  j["method"] = "fd";
  j["relative_step"] = args.relative_step;
  j["fixed_strokes"] = g.fixed_strokes;
  j["evaluations"] = g.evaluations;
  j["wall_time_s"] = g.wall_time_s;
  j["sets"] = args.sets;
  j["ok"] = g.ok;
  j["message"] = g.message;
  if (g.ok) {
    j["value"] = g.objective;
    nlohmann::json params = nlohmann::json::object();
    for (const auto& e : g.entries)
      params[e.name] = {{"value", e.value},
                        {"unit", e.unit},
                        {"derivative", e.derivative},
                        {"derivative_unit", g.objective_unit + "/" + e.unit},
                        {"elasticity", std::isfinite(e.elasticity) ? nlohmann::json(e.elasticity)
                                                                   : nlohmann::json()},
                        {"step", e.step},
                        {"one_sided", e.one_sided}};
    j["parameters"] = params;
  }
  std::filesystem::create_directories(args.out_dir);
  io::WriteJsonAtomically(std::filesystem::path(args.out_dir) / "gradient.json", j);
  if (!args.quiet) {
    if (g.ok) {
      fmt::print("{} = {:.10g} {}\n", objective.text(), g.objective, g.objective_unit);
      fmt::print("{:<32} {:>14} {:>16} {:>12}\n", "parameter", "value", "derivative", "elasticity");
      for (const auto& e : g.entries)
        fmt::print("{:<32} {:>14.6g} {:>16.6g} {:>12.4g}{}\n", e.name, e.value, e.derivative,
                   e.elasticity, e.one_sided ? "  (off-centre: at a bound)" : "");
    } else {
      fmt::print("FAILED: {}\n", g.message);
    }
    fmt::print("wrote {} ({} evaluations, {:.3g} s)\n",
               (std::filesystem::path(args.out_dir) / "gradient.json").string(), g.evaluations,
               g.wall_time_s);
  }
  return g.ok ? 0 : 1;
}

}  // namespace rowflow::app
