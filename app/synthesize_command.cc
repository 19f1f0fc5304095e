#include "app/synthesize_command.h"

#include <fmt/format.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "optimize/calibration/wave_calibration.h"
#include "solver/io/atomic_file.h"
#include "solver/io/config_reader.h"
#include "solver/io/csv_writer.h"
#include "solver/model/parameter_registry.h"
#include "solver/model/scull_run.h"

namespace rowflow::app {

namespace fs = std::filesystem;


int RunSynthesize(const SynthesizeArgs& args) {
  CaseConfig config;
  calibration::VideoOptions video = args.video;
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
  } catch (const std::runtime_error& e) {
    fmt::print(stderr, "rowflow synthesize: {}\n", e.what());
    return 1;
  }
  const int steps = film.steps;
  // Frames the view saw nothing of are dropped (the reader refuses them).
  const calibration::WaveFrames& all = film.frames;
  calibration::WaveFrames kept = all;
  kept.time_s.clear();
  kept.eta_m.clear();
  io::CsvTimeSeries track({"time_s", "surge_m", "heave_m", "pitch_rad"});
  const size_t n = all.nx() * all.ny();
  size_t dropped = 0, masked = 0;
  for (size_t t = 0; t < all.nt(); ++t) {
    const size_t valid = all.ValidPixels(t);
    if (valid == 0) {
      ++dropped;
      continue;
    }
    masked += n - valid;
    kept.time_s.push_back(all.time_s[t]);
    kept.eta_m.insert(kept.eta_m.end(), all.eta_m.begin() + t * n, all.eta_m.begin() + (t + 1) * n);
    const calibration::BoatTrackPoint& b = film.track[t];
    track.AddRow({b.time_s, b.surge_m, b.heave_m, b.pitch_rad});
  }
  if (kept.nt() == 0) {
    fmt::print(stderr,
               "rowflow synthesize: no frame has a valid pixel ({} frames from {} s): the field of view [{}, {}] x "
               "[{}, {}] m ({}) misses the model's domain, or the run ends before start_s\n",
               all.nt(), video.start_s, video.x_min_m, video.x_max_m, video.y_min_m, video.y_max_m, video.frame);
    return 2;
  }
  const fs::path out(args.out_path);
  const fs::path stem = out.parent_path() / out.stem();
  try {
    calibration::WriteWaveFrames(out, kept);
    track.WriteAtomically(stem.string() + "_track.csv");
    nlohmann::json j;
    j["case"] = args.case_path;
    j["sets"] = args.sets;
    j["data"] = out.filename().string();
    j["track"] = stem.filename().string() + "_track.csv";
    j["video"] = {{"frame", video.frame},
                  {"x_min_m", video.x_min_m},
                  {"x_max_m", video.x_max_m},
                  {"y_min_m", video.y_min_m},
                  {"y_max_m", video.y_max_m},
                  {"pixel_m", video.pixel_m},
                  {"frame_rate_hz", video.frame_rate_hz},
                  {"start_s", video.start_s},
                  {"hull_margin_m", video.hull_margin_m},
                  {"glare_patches", video.glare_patches},
                  {"glare_radius_m", video.glare_radius_m},
                  {"noise_m", video.noise_m},
                  {"seed", video.seed}};
    j["frames_written"] = kept.nt();
    j["frames_dropped_without_valid_pixels"] = dropped;
    j["masked_fraction"] = static_cast<double>(masked) / static_cast<double>(kept.nt() * n);
    j["model_steps"] = steps;
    // The calibration parameters' values in the case run (the twin's truth).
    for (const char* name : {"flow.chezy_m05_s", "drag.friction_scale", "drag.ittc_b"})
      j["truth"][name] = calibration::CalibrationParameterValue(config, name);
    j["model_frame"] = config.frame;
    io::WriteJsonAtomically(stem.string() + ".json", j);
    if (!args.quiet)
      fmt::print("wrote {} ({} frames, {} dropped, {:.1f} % of pixels masked), {}_track.csv, {}.json\n",
                 out.string(), kept.nt(), dropped, 100.0 * j["masked_fraction"].get<double>(), stem.string(),
                 stem.string());
  } catch (const std::exception& e) {
    fmt::print(stderr, "rowflow synthesize: {}\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace rowflow::app
