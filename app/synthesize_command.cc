#include "app/synthesize_command.h"

#include <fmt/format.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "optimize/calibration/twin_data.h"
#include "optimize/calibration/wave_calibration.h"
#include "solver/io/atomic_file.h"
#include "solver/io/config_reader.h"
#include "solver/model/parameter_registry.h"
#include "solver/model/scull_run.h"

namespace rowflow::app {

namespace fs = std::filesystem;


int RunSynthesize(const SynthesizeArgs& args) {
  CaseConfig config;
  calibration::VideoOptions video = args.video;
  calibration::TwinNoise noise = args.noise;
  try {
    config = ReadCaseConfig(args.case_path);
    if (!config.scull) throw std::invalid_argument("the case has no [boat]: not a scull case");
    if (config.scull->mode != "flow")
      throw std::invalid_argument(fmt::format("scull.mode = \"{}\": the waves need the flow mode", config.scull->mode));
    config = ApplyParameterAssignments(config, args.sets);
    if (!args.fov.empty()) {
      if (args.fov.size() != 4)
        throw std::invalid_argument(fmt::format("--fov takes x_min,x_max,y_min,y_max (m): {} values given", args.fov.size()));
      video.x_min_m = args.fov[0];
      video.x_max_m = args.fov[1];
      video.y_min_m = args.fov[2];
      video.y_max_m = args.fov[3];
    }
    std::string error;
    if (!video.IsValid(&error)) throw std::invalid_argument(error);
    noise.waves_m = video.noise_m;
    noise.seed = video.seed;
    if (!noise.IsValid(&error)) throw std::invalid_argument(error);
    if (fs::path(args.out_path).extension() != ".nc")
      throw std::invalid_argument(fmt::format("--out {}: the data file's name ends in .nc", args.out_path));
    const fs::path dir = fs::path(args.out_path).parent_path();
    if (!dir.empty() && !fs::is_directory(dir))
      throw std::invalid_argument(fmt::format("--out {}: directory {} does not exist", args.out_path, dir.string()));
  } catch (const std::exception& e) {
    fmt::print(stderr, "rowflow synthesize: {}\n", e.what());
    return 2;
  }

  const ScullObserver observer = [&](const ScullProgress& p, const ScullState&) {
    if (!args.quiet && p.step % 200 == 0)
      fmt::print("  step {:6d}  t = {:8.3f} s  wall {:7.1f} s  speed {:.3f} m/s\n", p.step, p.time_s, p.wall_time_s,
                 p.speed_m_s);
  };
  if (!args.quiet)
    fmt::print("rowflow synthesize: {} -> {} ({} frame, {:.0f} Hz, pixels of {} m, noise {} m)\n", args.case_path,
               args.out_path, video.frame, video.frame_rate_hz, video.pixel_m, video.noise_m);
  calibration::SynthesizedVideo film;
  try {
    film = calibration::SynthesizeScullVideo(config, video, observer);
  } catch (const std::invalid_argument& e) {  // the case cannot be built
    fmt::print(stderr, "rowflow synthesize: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {  // the run failed
    fmt::print(stderr, "rowflow synthesize: {}\n", e.what());
    return 1;
  }
  const calibration::TwinData twin = calibration::MakeTwinData(film, noise);
  if (twin.frames.nt() == 0) {
    fmt::print(stderr,
               "rowflow synthesize: no frame has a valid pixel ({} frames from {} s): the field of view [{}, {}] x "
               "[{}, {}] m ({}) misses the model's domain, or the run ends before start_s\n",
               film.clean.nt(), video.start_s, video.x_min_m, video.x_max_m, video.y_min_m, video.y_max_m,
               video.frame);
    return 2;
  }
  try {
    nlohmann::json j = calibration::TwinProvenance(config, video, noise, film.steps);
    j["case"] = args.case_path;
    j["sets"] = args.sets;
    calibration::WriteTwinData(args.out_path, twin, j);
    const fs::path stem = fs::path(args.out_path).parent_path() / fs::path(args.out_path).stem();
    if (!args.quiet)
      fmt::print("wrote {} ({} frames, {} dropped, {:.1f} % of pixels masked), {}_track.csv, {}.json\n",
                 args.out_path, twin.frames.nt(), twin.dropped_frames, 100.0 * twin.masked_fraction, stem.string(),
                 stem.string());
  } catch (const std::exception& e) {
    fmt::print(stderr, "rowflow synthesize: {}\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace rowflow::app
