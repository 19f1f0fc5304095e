#include "optimize/calibration/calibration_study.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "optimize/calibration/wave_calibration.h"
#include "solver/io/config_reader.h"

namespace rowflow::calibration {

namespace fs = std::filesystem;

namespace {

// gauge_names, gauge_x_m, gauge_y_m and gauges_frame of `t` (the [data] or
// [synthesis] table); none when gauge_names is absent.
WaveGaugeSeries GaugeLayout(io::ConfigTable& t, const std::string& path, const std::string& table) {
  WaveGaugeSeries s;
  const std::vector<std::string> names = t.GetStrings("gauge_names", {});
  const std::vector<double> x = t.GetDoubles("gauge_x_m", {}, -1e5, 1e5), y = t.GetDoubles("gauge_y_m", {}, -1e5, 1e5);
  s.frame = t.GetString("gauges_frame", s.frame, {"earth_fixed", "boat_fixed"});
  if (x.size() != names.size() || y.size() != names.size())
    throw io::ConfigError(fmt::format("{}: {}.gauge_names has {} names, gauge_x_m {} and gauge_y_m {} values: give one "
                                      "position per gauge",
                                      path, table, names.size(), x.size(), y.size()));
  for (size_t g = 0; g < names.size(); ++g) s.gauges.push_back({names[g], x[g], y[g]});
  return s;
}

}  // namespace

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
  if (root.Has("refined_case")) {
    s.refined_case_path = resolve(root.RequireString("refined_case"));
    if (!fs::is_regular_file(s.refined_case_path))
      throw io::ConfigError(fmt::format("{}: refined_case = \"{}\": no such file", path, s.refined_case_path));
  }
  io::ConfigTable data = root.Table("data");
  if (root.Has("synthesis")) {
    io::ConfigTable syn = root.Table("synthesis");
    TwinSynthesis t;
    t.truth_case_path = resolve(syn.RequireString("truth_case"));
    if (!fs::is_regular_file(t.truth_case_path))
      throw io::ConfigError(fmt::format("{}: synthesis.truth_case = \"{}\": no such file", path, t.truth_case_path));
    t.sets = syn.GetStrings("set", {});
    t.noise.time_offset_s = syn.GetDouble("time_offset_s", 0.0, -10.0, 10.0);
    t.noise.datum_offset_m = syn.GetDouble("datum_offset_m", 0.0, -1.0, 1.0);
    t.noise.waves_m = syn.GetDouble("noise_m", 0.001, 0.0, 1.0);
    t.noise.surge_m = syn.GetDouble("track_noise_surge_m", 0.005, 0.0, 10.0);
    t.noise.heave_m = syn.GetDouble("track_noise_heave_m", 0.001, 0.0, 1.0);
    t.noise.pitch_rad = syn.GetDouble("track_noise_pitch_rad", 0.001, 0.0, 0.1);
    t.use_track = syn.GetBool("use_track", true);
    t.noise.seed = static_cast<std::uint64_t>(syn.GetInt("seed", 1, 0, 1 << 30));
    t.draws = syn.GetInt("draws", 1, 1, 1000);
    VideoOptions& v = t.video;
    v.frame = syn.GetString("frame", v.frame, {"earth_fixed", "boat_fixed"});
    const std::vector<double> fov = syn.GetDoubles("fov_m", {v.x_min_m, v.x_max_m, v.y_min_m, v.y_max_m}, -1e4, 1e4);
    if (fov.size() != 4)
      throw io::ConfigError(fmt::format("{}: synthesis.fov_m has {} values: give x_min, x_max, y_min, y_max (m)", path,
                                        fov.size()));
    v.x_min_m = fov[0];
    v.x_max_m = fov[1];
    v.y_min_m = fov[2];
    v.y_max_m = fov[3];
    v.pixel_m = syn.GetDouble("pixel_m", v.pixel_m, 1e-3, 10.0);
    v.frame_rate_hz = syn.GetDouble("frame_rate_hz", v.frame_rate_hz, 0.1, 1000.0);
    v.start_s = syn.GetDouble("start_s", v.start_s, 0.0, 1e6);
    v.max_frames = syn.GetInt("max_frames", v.max_frames, 1, 1000000);
    v.hull_margin_m = syn.GetDouble("hull_margin_m", v.hull_margin_m, 0.0, 10.0);
    v.glare_patches = syn.GetInt("glare_patches", v.glare_patches, 0, 1000);
    v.glare_radius_m = syn.GetDouble("glare_radius_m", v.glare_radius_m, 0.0, 100.0);
    v.noise_m = t.noise.waves_m;
    v.seed = t.noise.seed;
    t.gauges = GaugeLayout(syn, path, "synthesis");
    t.gauge_rate_hz = syn.GetDouble("gauge_rate_hz", t.gauge_rate_hz, 0.1, 1000.0);
    t.gauge_start_s = syn.GetDouble("gauge_start_s", t.gauge_start_s, 0.0, 1e6);
    t.gauge_noise_m = syn.GetDouble("gauge_noise_m", t.gauge_noise_m, 1e-6, 1.0);
    s.gauges.series = t.gauges;
    s.gauges.sigma_m = t.gauge_noise_m;
    std::string error;
    if (!v.IsValid(&error)) throw io::ConfigError(path + ": synthesis: " + error);
    if (!t.noise.IsValid(&error)) throw io::ConfigError(path + ": synthesis: " + error);
    if (data.Has("waves") || data.Has("track") || data.Has("gauges"))
      throw io::ConfigError(fmt::format(
          "{}: [synthesis] makes the data: data.waves, data.track and data.gauges must be absent", path));
    if (t.use_track) {
      s.track.sigma_surge_m = t.noise.surge_m;
      s.track.sigma_heave_m = t.noise.heave_m;
      s.track.sigma_pitch_rad = t.noise.pitch_rad;
    }
    s.synthesis = t;
  } else {
    s.waves_path = resolve(data.RequireString("waves"));
    if (!fs::is_regular_file(s.waves_path))
      throw io::ConfigError(fmt::format("{}: data.waves = \"{}\": no such file", path, s.waves_path));
    if (data.Has("track")) {
      s.track_path = resolve(data.RequireString("track"));
      if (!fs::is_regular_file(s.track_path))
        throw io::ConfigError(fmt::format("{}: data.track = \"{}\": no such file", path, s.track_path));
    }
    s.gauges.series = GaugeLayout(data, path, "data");
    if (data.Has("gauges")) {
      s.gauges_path = resolve(data.RequireString("gauges"));
      if (!fs::is_regular_file(s.gauges_path))
        throw io::ConfigError(fmt::format("{}: data.gauges = \"{}\": no such file", path, s.gauges_path));
      if (s.gauges.series.gauges.empty())
        throw io::ConfigError(fmt::format("{}: data.gauges is given but data.gauge_names is not", path));
    }
    s.gauges.sigma_m = data.GetDouble("gauges_sigma_m", s.gauges.sigma_m, 1e-6, 1.0);
  }
  s.track.sigma_surge_m = data.GetDouble("track_sigma_surge_m", s.track.sigma_surge_m, 0.0, 10.0);
  s.track.sigma_heave_m = data.GetDouble("track_sigma_heave_m", s.track.sigma_heave_m, 0.0, 1.0);
  s.track.sigma_pitch_rad = data.GetDouble("track_sigma_pitch_rad", s.track.sigma_pitch_rad, 0.0, 0.1);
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
                                      "drag.friction_scale, drag.ittc_b, data.time_offset_s, data.datum_offset_m",
                                      path));
  for (size_t i = 0; i < params->size(); ++i) {
    const toml::table* t = (*params)[i].as_table();
    if (!t) throw io::ConfigError(fmt::format("{}: parameters[{}] is not a table", path, i));
    CalibrationParameter p;
    const std::string key = fmt::format("parameters[{}]", i);
    auto number = [&](const char* k) {
      const std::optional<double> v = (*t)[k].is_number() ? (*t)[k].value<double>() : std::nullopt;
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
    if (!(p.lower < p.upper) || !(p.initial >= p.lower && p.initial <= p.upper))
      throw io::ConfigError(fmt::format("{}: {} ({}): initial = {} must lie in [lower = {}, upper = {}]", path, key,
                                        p.name, p.initial, p.lower, p.upper));
    if (double lo = 0, hi = 0; CalibrationParameterRange(p.name, &lo, &hi) && !(p.lower >= lo && p.upper <= hi))
      throw io::ConfigError(fmt::format("{}: {} ({}): [lower = {}, upper = {}] {}: allowed within [{}, {}] {}", path,
                                        key, p.name, p.lower, p.upper, CalibrationParameterUnit(p.name), lo, hi,
                                        CalibrationParameterUnit(p.name)));
    if (!IsNuisanceParameter(p.name) && p.initial == 0.0)
      throw io::ConfigError(fmt::format("{}: {} ({}): initial = 0: a model parameter's start must be non-zero", path,
                                        key, p.name));

    s.parameters.push_back(p);
  }
  root.Has("parameters");  // read above through toml++: known to the unknown-key check
  io::ConfigTable solver = root.Table("solver");
  s.options.max_iterations = solver.GetInt("max_iterations", s.options.max_iterations, 1, 1000);
  s.options.identifiability_threshold =
      solver.GetDouble("identifiability_threshold", s.options.identifiability_threshold, 1e-12, 0.5);
  s.options.loss = solver.GetString("loss", s.options.loss, {"none", "huber", "cauchy"});
  s.options.loss_scale = solver.GetDouble("loss_scale", s.options.loss_scale, 1e-3, 100.0);
  io::CheckOptions(s.options, path);
  root.CheckNoUnknownKeys();
  return s;
}

}  // namespace rowflow::calibration
