#include "optimize/sensitivity/sensitivity_study.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "optimize/study_section.h"

namespace rowflow::sensitivity {

namespace fs = std::filesystem;
using optimize::StudySection;

SensitivityStudy ReadSensitivityStudy(const std::string& path) {
  SensitivityStudy s;
  optimize::StudyConfig& p = s.problem;
  p.path = path;
  p.text = optimize::ReadStudyText(path, "study file");
  toml::table root = optimize::ParseStudyToml(p.text, path);
  StudySection top(path, "", &root);
  s.name = top.String("name", fs::path(path).stem().string());
  p.name = s.name;
  s.description = top.String("description", "");
  s.note = top.String("note", "");
  optimize::ReadStudyProblem(top, p, optimize::StudyUse::kSensitivity);
  p.confirm = false;

  const toml::node* outputs = top.Get("outputs");
  if (!p.analytic.empty()) {
    if (outputs) top.Fail("outputs", "not with problem.analytic (its one output is the function's value)");
    s.outputs = {p.analytic};
  } else {
    const toml::array* a = outputs ? outputs->as_array() : nullptr;
    if (!a || a->empty()) top.Fail("outputs", "required: an array of output names, e.g. [\"mean_speed_m_s\"]");
    for (size_t i = 0; i < a->size(); ++i) {
      const auto v = (*a)[i].value<std::string>();
      if (!v || v->empty()) top.Fail(fmt::format("outputs[{}]", i), "expected an output name");
      if (std::find(s.outputs.begin(), s.outputs.end(), *v) != s.outputs.end())
        top.Fail(fmt::format("outputs[{}]", i), fmt::format("\"{}\" is listed twice", *v));
      s.outputs.push_back(*v);
    }
  }

  StudySection ranges = top.Table("ranges");
  if (const std::string c = ranges.String("calibrated", ""); !c.empty()) {
    const fs::path cp = fs::path(c).is_absolute() ? fs::path(c) : fs::path(path).parent_path() / c;
    s.calibrated_path = cp.lexically_normal().string();
    if (!fs::is_regular_file(s.calibrated_path))
      ranges.Fail("calibrated", fmt::format("\"{}\" does not exist", s.calibrated_path));
  }
  ranges.CheckNoUnknownKeys();

  const toml::node* params = top.Get("parameters");
  const toml::array* pa = params ? params->as_array() : nullptr;
  if (!pa || pa->empty()) top.Fail("parameters", "required: [[parameters]] tables (at least one)");
  for (size_t i = 0; i < pa->size(); ++i) {
    if (!(*pa)[i].is_table()) top.Fail(fmt::format("parameters[{}]", i), "expected a table");
    StudySection t(path, fmt::format("parameters[{}].", i), (*pa)[i].as_table());
    StudyParameter q;
    q.name = t.String("name", "");
    if (q.name.empty()) t.Fail("name", "required: a registry parameter (rowflow parameters CASE)");
    for (const StudyParameter& other : s.parameters)
      if (other.name == q.name) t.Fail("name", fmt::format("\"{}\" is listed twice", q.name));
    const std::string from = t.String("from", "", {"calibrated"});
    q.distribution = t.String("distribution", from.empty() ? "uniform" : "calibrated",
                              from.empty() ? std::vector<std::string>{"uniform", "normal"}
                                           : std::vector<std::string>{"calibrated"});
    if (!from.empty() && s.calibrated_path.empty())
      t.Fail("from", "\"calibrated\" needs [ranges] calibrated = \"PATH/calibrated.json\"");
    q.lower = t.Double("lower", q.lower, -1e300, 1e300);
    q.upper = t.Double("upper", q.upper, -1e300, 1e300);
    if (q.distribution == "uniform" && !(q.lower < q.upper))
      t.Fail(std::isnan(q.lower) ? "lower" : "upper",
             fmt::format("a uniform parameter needs lower < upper (lower = {}, upper = {})", q.lower, q.upper));
    if (q.distribution == "normal") {
      q.mean = t.Double("mean", q.mean, -1e300, 1e300);
      q.std = t.Double("std", q.std, 0.0, 1e300);
      if (std::isnan(q.mean)) t.Fail("mean", "required for distribution = \"normal\"");
      if (!(q.std > 0.0)) t.Fail("std", fmt::format("{}: a normal parameter needs std > 0", q.std));
    }
    t.CheckNoUnknownKeys();
    s.parameters.push_back(q);
  }

  StudySection local = top.Table("local");
  s.local.enabled = local.Bool("enabled", s.local.enabled);
  s.local.verify = local.Bool("verify", s.local.verify);
  s.local.fd_relative_step = local.Double("fd_relative_step", s.local.fd_relative_step, 1e-10, 0.1);
  s.local.tolerance = local.Double("tolerance", s.local.tolerance, 1e-14, 1.0);
  local.CheckNoUnknownKeys();

  StudySection morris = top.Table("morris");
  s.morris_enabled = morris.Bool("enabled", s.morris_enabled);
  s.morris.trajectories = morris.Int("trajectories", s.morris.trajectories, 2, 100000);
  s.morris.levels = morris.Int("levels", s.morris.levels, 2, 1000);
  s.morris.seed = static_cast<uint64_t>(morris.Int("seed", static_cast<int>(s.morris.seed), 0, 2147483647));
  s.relative_threshold = morris.Double("relative_threshold", s.relative_threshold, 0.0, 1.0);
  s.max_survivors = morris.Int("max_survivors", s.max_survivors, 1, 10000);
  morris.CheckNoUnknownKeys();
  io::CheckOptions(s.morris, path + ": [morris]");

  StudySection sobol = top.Table("sobol");
  s.sobol_enabled = sobol.Bool("enabled", s.sobol_enabled);
  s.sobol.base_samples = sobol.Int("base_samples", 32, 8, 10000000);
  s.sobol.seed = static_cast<uint64_t>(sobol.Int("seed", 2, 0, 2147483647));
  s.sobol.bootstrap_resamples = sobol.Int("bootstrap_resamples", s.sobol.bootstrap_resamples, 0, 100000);
  s.sobol.confidence = sobol.Double("confidence", s.sobol.confidence, 0.5, 0.999);
  sobol.CheckNoUnknownKeys();
  io::CheckOptions(s.sobol, path + ": [sobol]");

  StudySection dgsm = top.Table("dgsm");
  s.dgsm_enabled = dgsm.Bool("enabled", s.dgsm_enabled);
  s.dgsm_samples = dgsm.Int("samples", s.dgsm_samples, 2, 10000000);
  s.dgsm_seed = static_cast<uint64_t>(dgsm.Int("seed", static_cast<int>(s.dgsm_seed), 0, 2147483647));
  dgsm.CheckNoUnknownKeys();

  StudySection batch = top.Table("batch");
  s.threads = batch.Int("threads", s.threads, 0, 256);
  batch.CheckNoUnknownKeys();

  if (!s.local.enabled && !s.morris_enabled && !s.sobol_enabled && !s.dgsm_enabled)
    top.Fail("local", "every method is disabled: enable at least one of [local], [morris], [sobol], [dgsm]");
  top.CheckNoUnknownKeys();
  return s;
}

std::vector<SensitivityParameter> ResolveParameters(const SensitivityStudy& study,
                                                    const std::vector<ParameterSource>& known) {
  auto find = [&](const std::string& name) -> const ParameterSource* {
    for (const ParameterSource& k : known)
      if (k.name == name) return &k;
    return nullptr;
  };
  nlohmann::json calibrated;
  if (!study.calibrated_path.empty()) {
    std::ifstream in(study.calibrated_path);
    try {
      calibrated = nlohmann::json::parse(in);
    } catch (const std::exception& e) {
      throw std::invalid_argument(fmt::format("[ranges] calibrated = \"{}\": not JSON: {}", study.calibrated_path,
                                              e.what()));
    }
    if (!calibrated.contains("parameters") || !calibrated["parameters"].is_object())
      throw std::invalid_argument(
          fmt::format("[ranges] calibrated = \"{}\": no \"parameters\" object (not a rowflow calibrate output)",
                      study.calibrated_path));
  }
  std::vector<SensitivityParameter> out;
  for (const StudyParameter& q : study.parameters) {
    const ParameterSource* k = find(q.name);
    if (!k) {
      std::string names;
      for (const ParameterSource& s : known) names += (names.empty() ? "" : ", ") + s.name;
      throw std::invalid_argument(fmt::format("parameters: \"{}\" is not a parameter of this problem; it has: {}",
                                              q.name, names));
    }
    SensitivityParameter p;
    p.name = q.name;
    p.unit = k->unit;
    p.nominal = k->value;
    p.source = "study";
    if (q.distribution == "uniform") {
      p.distribution = Distribution::kUniform;
      p.lower = q.lower;
      p.upper = q.upper;
    } else {
      p.distribution = Distribution::kNormal;
      if (q.distribution == "normal") {
        p.mean = q.mean;
        p.std = q.std;
      } else {
        // The calibration's name for it: the registry's, or the friction
        // scale (1 + k) a for drag.ittc_a, divided by the case's (1 + k).
        const nlohmann::json& c = calibrated["parameters"];
        double scale = 1.0;
        std::string cname = q.name;
        if (!c.contains(cname) && q.name == "drag.ittc_a" && c.contains("drag.friction_scale")) {
          cname = "drag.friction_scale";
          const ParameterSource* kf = find("drag.form_factor_k");
          scale = 1.0 / (1.0 + (kf ? kf->value : 0.0));
        }
        if (!c.contains(cname))
          throw std::invalid_argument(fmt::format("parameters: \"{}\" from = \"calibrated\": {} has no such parameter",
                                                  q.name, study.calibrated_path));
        const nlohmann::json& e = c[cname];
        if (!e.contains("estimate") || !e["estimate"].is_number() || !e.contains("std") || !e["std"].is_number())
          throw std::invalid_argument(fmt::format(
              "parameters: \"{}\" from = \"calibrated\": {} gives {} no estimate and std (not identified?)", q.name,
              study.calibrated_path, cname));
        p.mean = scale * e["estimate"].get<double>();
        p.std = scale * e["std"].get<double>();
        p.source = study.calibrated_path + (cname == q.name ? "" : fmt::format(" ({} / (1 + k))", cname));
      }
      p.lower = std::isnan(q.lower) ? std::max(k->lower, p.mean - 4.0 * p.std) : q.lower;
      p.upper = std::isnan(q.upper) ? std::min(k->upper, p.mean + 4.0 * p.std) : q.upper;
      p.nominal = p.mean;
    }
    if (p.lower < k->lower || p.upper > k->upper)
      throw std::invalid_argument(fmt::format("parameters: {} range [{}, {}] {} leaves the allowed [{}, {}]", q.name,
                                              p.lower, p.upper, p.unit, k->lower, k->upper));
    std::string error;
    if (!p.IsValid(&error)) throw std::invalid_argument("parameters: " + error);
    out.push_back(p);
  }
  return out;
}

}  // namespace rowflow::sensitivity
