#include "optimize/calibration/calibration_study.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "solver/io/config_reader.h"

namespace rowflow::calibration {

namespace fs = std::filesystem;

CalibrationStudy ReadCalibrationStudy(const std::string& path) {
  io::ConfigTable root = io::ConfigTable::FromFile(path);
  CalibrationStudy s;
  s.path = path;
  const fs::path dir = fs::path(path).parent_path();
  auto resolve = [&](const std::string& p) { return fs::path(p).is_absolute() ? p : (dir / p).string(); };
  s.case_path = resolve(root.RequireString("case"));
  {
    std::ifstream in(s.case_path);
    if (!in) throw io::ConfigError(fmt::format("{}: case = \"{}\": cannot read {}", path, s.case_path, s.case_path));
    std::ostringstream buf;
    buf << in.rdbuf();
    s.case_text = buf.str();
  }
  io::ConfigTable data = root.Table("data");
  s.waves_path = resolve(data.RequireString("waves"));
  if (!fs::is_regular_file(s.waves_path))
    throw io::ConfigError(fmt::format("{}: data.waves = \"{}\": no such file", path, s.waves_path));
  s.options.sigma_m = data.GetDouble("sigma_m", 0.0, 0.0, 10.0);
  io::ConfigTable names = data.Table("names");
  s.names.time = names.GetString("time", s.names.time);
  s.names.x = names.GetString("x", s.names.x);
  s.names.y = names.GetString("y", s.names.y);
  s.names.elevation = names.GetString("elevation", s.names.elevation);
  s.names.frame_attribute = names.GetString("frame_attribute", s.names.frame_attribute);
  s.names.frame_default = names.GetString("frame_default", "", {"", "earth_fixed", "boat_fixed"});
  io::CheckOptions(s.names, path);
  const toml::table root_table = toml::parse_file(path);
  const toml::array* params = root_table["parameters"].as_array();
  if (!params || params->empty())
    throw io::ConfigError(fmt::format("{}: [[parameters]] is missing: name at least one of flow.chezy_m05_s, "
                                      "drag.friction_scale, drag.ittc_b",
                                      path));
  for (size_t i = 0; i < params->size(); ++i) {
    const toml::table* t = (*params)[i].as_table();
    if (!t) throw io::ConfigError(fmt::format("{}: parameters[{}] is not a table", path, i));
    CalibrationParameter p;
    const std::string key = fmt::format("parameters[{}]", i);
    auto number = [&](const char* k) {
      const std::optional<double> v = (*t)[k].value<double>();
      if (!v) throw io::ConfigError(fmt::format("{}: {}.{} is missing or not a number", path, key, k));
      return *v;
    };
    const std::optional<std::string> name = (*t)["name"].value<std::string>();
    if (!name) throw io::ConfigError(fmt::format("{}: {}.name is missing", path, key));
    p.name = *name;
    p.initial = number("initial");
    p.lower = number("lower");
    p.upper = number("upper");
    for (const auto& [k, v] : *t)
      if (k != "name" && k != "initial" && k != "lower" && k != "upper")
        throw io::ConfigError(fmt::format("{}: unknown key {}.{} (known: name, initial, lower, upper)", path, key,
                                          std::string(k.str())));
    if (!(p.lower < p.upper) || !(p.initial >= p.lower && p.initial <= p.upper) || p.initial == 0.0)
      throw io::ConfigError(fmt::format("{}: {} ({}): initial = {} must be non-zero and lie in [lower = {}, upper "
                                        "= {}]",
                                        path, key, p.name, p.initial, p.lower, p.upper));
    s.parameters.push_back(p);
  }
  root.Has("parameters");  // read above through toml++: known to the unknown-key check
  io::ConfigTable solver = root.Table("solver");
  s.options.max_iterations = solver.GetInt("max_iterations", s.options.max_iterations, 1, 1000);
  s.options.identifiability_threshold =
      solver.GetDouble("identifiability_threshold", s.options.identifiability_threshold, 1e-12, 0.5);
  io::CheckOptions(s.options, path);
  root.CheckNoUnknownKeys();
  return s;
}

}  // namespace rowflow::calibration
