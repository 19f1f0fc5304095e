#include "app/calibrate_command.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "optimize/calibration/calibration_study.h"
#include "solver/io/atomic_file.h"
#include "solver/io/config_reader.h"
#include "solver/model/parameter_registry.h"

namespace rowflow::app {

namespace fs = std::filesystem;

namespace {
// JSON null for a NaN (not identified), the number otherwise.
nlohmann::json Number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// The registry parameter a calibration parameter is written through.
std::string RegistryName(const std::string& name) { return name == "drag.friction_scale" ? "drag.ittc_a" : name; }
}  // namespace

int RunCalibrate(const CalibrateArgs& args) {
  calibration::CalibrationStudy study;
  CaseConfig config;
  calibration::WaveFrames data;
  nlohmann::json truth;
  try {
    study = calibration::ReadCalibrationStudy(args.study_path);
    config = ParseCaseConfig(study.case_text, study.case_path);
    if (!config.scull || config.scull->mode != "flow")
      throw std::invalid_argument(fmt::format("{}: case {} is not a scull case in flow mode", args.study_path,
                                              study.case_path));
    for (const auto& p : study.parameters) calibration::CalibrationParameterValue(config, p.name);
    data = calibration::ReadWaveFrames(study.waves_path, study.names);
    // Synthesized data name their truth beside them.
    const fs::path provenance = fs::path(study.waves_path).replace_extension(".json");
    if (fs::is_regular_file(provenance)) {
      std::ifstream in(provenance);
      const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
      if (j.is_object() && j.contains("truth")) truth = j["truth"];
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "rowflow calibrate: {}\n", e.what());
    return 2;
  }
  std::error_code ec;
  fs::create_directories(args.out_dir, ec);
  if (ec) {
    fmt::print(stderr, "rowflow calibrate: --out {}: {}\n", args.out_dir, ec.message());
    return 2;
  }
  calibration::CalibrationOptions options = study.options;
  options.progress = !args.quiet;
  if (!args.quiet)
    fmt::print("rowflow calibrate: {} ({} parameters, {} frames of {} x {} pixels)\n", args.study_path,
               study.parameters.size(), data.nt(), data.nx(), data.ny());
  const calibration::CalibrationResult r = calibration::CalibrateWaves(config, data, study.parameters, options);
  nlohmann::json j;
  j["study"] = args.study_path;
  j["case"] = study.case_path;
  j["data"] = study.waves_path;
  j["ok"] = r.ok;
  j["message"] = r.message;
  j["termination"] = r.termination;
  j["initial_cost"] = r.initial_cost;
  j["final_cost"] = r.final_cost;
  j["iterations"] = r.iterations;
  j["observations"] = r.observations;
  j["uncovered_observations"] = r.uncovered_observations;
  j["sigma_m"] = r.sigma_m;
  j["forward_runs"] = r.forward_runs;
  j["tangent_sweeps"] = r.tangent_sweeps;
  j["wall_time_s"] = r.wall_time_s;
  const fs::path out = args.out_dir;
  if (!r.ok) {
    io::WriteJsonAtomically(out / "calibrated.json", j);
    fmt::print(stderr, "rowflow calibrate: {}\n", r.message);
    return 1;
  }
  const size_t n = study.parameters.size();
  for (size_t i = 0; i < n; ++i) {
    const auto& p = study.parameters[i];
    nlohmann::json e = {{"estimate", r.estimate[i]},
                        {"std", Number(r.standard_deviation[i])},
                        {"identified", static_cast<bool>(r.identified[i])},
                        {"initial", p.initial},
                        {"lower", p.lower},
                        {"upper", p.upper}};
    if (truth.contains(p.name)) e["true"] = truth[p.name];
    j["parameters"][p.name] = e;
  }
  for (size_t i = 0; i < n; ++i)
    for (size_t k = 0; k < n; ++k) {
      j["correlation"][r.names[i]][r.names[k]] = Number(r.correlation(i, k));
      j["covariance"][r.names[i]][r.names[k]] = Number(r.covariance(i, k));
    }
  for (Eigen::Index s = 0; s < r.singular_values.size(); ++s) {
    nlohmann::json dir;
    for (size_t i = 0; i < n; ++i) dir[r.names[i]] = r.singular_directions(i, s);
    j["singular_values"].push_back(r.singular_values[s]);
    j["singular_directions"].push_back(dir);
  }
  j["tangent_sweep_forward_units"] = r.tangent_sweep_forward_units;
  j["forward_units_per_iteration"] = r.forward_units_per_iteration;
  CaseConfig calibrated = config;
  std::vector<std::string> names;
  for (size_t i = 0; i < n; ++i) {
    calibrated = calibration::WithCalibrationParameter(calibrated, study.parameters[i].name, r.estimate[i]);
    names.push_back(RegistryName(study.parameters[i].name));
  }
  try {
    io::WriteFileAtomically(out / "best_case.toml",
                            CaseTomlWithParameters(study.case_text, study.case_path, ParameterRegistry(calibrated),
                                                   calibrated, names));
    j["best_case"] = (out / "best_case.toml").string();
    io::WriteJsonAtomically(out / "calibrated.json", j);
  } catch (const std::exception& e) {
    fmt::print(stderr, "rowflow calibrate: {}\n", e.what());
    return 1;
  }
  if (!args.quiet) {
    for (size_t i = 0; i < n; ++i)
      fmt::print("  {:<22} {:.6g} +- {} {}\n", study.parameters[i].name, r.estimate[i],
                 r.identified[i] ? fmt::format("{:.3g}", r.standard_deviation[i]) : std::string("(not identified)"),
                 truth.contains(study.parameters[i].name)
                     ? fmt::format("(true {:.6g})", truth[study.parameters[i].name].get<double>())
                     : std::string());
    fmt::print("{}\nwrote {}/calibrated.json, {}/best_case.toml\n", r.message, out.string(), out.string());
  }
  return 0;
}

}  // namespace rowflow::app
