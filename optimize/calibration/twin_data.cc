#include "optimize/calibration/twin_data.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "solver/io/atomic_file.h"
#include "solver/io/csv_writer.h"
#include "optimize/calibration/observation_operator.h"
#include "optimize/calibration/wave_calibration.h"
#include "solver/model/scull_model.h"

namespace rowflow::calibration {

namespace fs = std::filesystem;

bool TwinNoise::IsValid(std::string* error) const {
  const auto bad = [&](const char* key, double v, const char* range) {
    *error = fmt::format("twin.{} = {} is out of range {}", key, v, range);
    return false;
  };
  if (!(waves_m >= 0 && waves_m <= 1)) return bad("noise_m", waves_m, "[0, 1] m");
  if (!(surge_m >= 0 && surge_m <= 10)) return bad("track_noise_surge_m", surge_m, "[0, 10] m");
  if (!(heave_m >= 0 && heave_m <= 1)) return bad("track_noise_heave_m", heave_m, "[0, 1] m");
  if (!(pitch_rad >= 0 && pitch_rad <= 0.1)) return bad("track_noise_pitch_rad", pitch_rad, "[0, 0.1] rad");
  if (!(std::abs(time_offset_s) <= 10)) return bad("time_offset_s", time_offset_s, "[-10, 10] s");
  if (!(std::abs(datum_offset_m) <= 1)) return bad("datum_offset_m", datum_offset_m, "[-1, 1] m");
  return true;
}

TwinData MakeTwinData(const SynthesizedVideo& film, const TwinNoise& noise) {
  TwinData out;
  const WaveFrames& all = film.clean;
  WaveFrames& kept = out.frames;
  kept = all;
  kept.time_s.clear();
  kept.eta_m.clear();
  const size_t n = all.nx() * all.ny();
  size_t masked = 0;
  // The track's noise from its own stream of the seed.
  std::mt19937_64 rng(noise.seed * 0x2545f4914f6cdd1dULL + 7);
  std::normal_distribution<double> unit(0.0, 1.0);
  for (size_t t = 0; t < all.nt(); ++t) {
    const size_t valid = all.ValidPixels(t);
    if (valid == 0) {
      ++out.dropped_frames;
      continue;
    }
    masked += n - valid;
    kept.time_s.push_back(all.time_s[t] - noise.time_offset_s);
    for (size_t p = 0; p < n; ++p) kept.eta_m.push_back(all.eta_m[t * n + p] + noise.datum_offset_m);
    const BoatTrackPoint& b = film.track[t];
    out.track.time_s.push_back(b.time_s - noise.time_offset_s);
    out.track.surge_m.push_back(b.surge_m + noise.surge_m * unit(rng));
    out.track.heave_m.push_back(b.heave_m + noise.heave_m * unit(rng));
    out.track.pitch_rad.push_back(b.pitch_rad + noise.pitch_rad * unit(rng));
  }
  AddFrameNoise(&kept, noise.waves_m, noise.seed);
  out.masked_fraction = kept.nt() ? static_cast<double>(masked) / static_cast<double>(kept.nt() * n) : 0.0;
  return out;
}

nlohmann::json TwinProvenance(const CaseConfig& truth, const VideoOptions& video, const TwinNoise& noise,
                              int model_steps) {
  nlohmann::json j;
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
                {"glare_seed", video.seed}};
  j["noise"] = {{"noise_m", noise.waves_m},
                {"track_noise_surge_m", noise.surge_m},
                {"track_noise_heave_m", noise.heave_m},
                {"track_noise_pitch_rad", noise.pitch_rad},
                {"seed", noise.seed}};
  j["model_frame"] = truth.frame;
  j["model_steps"] = model_steps;
  for (const char* name : {"flow.chezy_m05_s", "drag.friction_scale", "drag.ittc_b"})
    j["truth"][name] = CalibrationParameterValue(truth, name);
  j["truth"]["data.time_offset_s"] = noise.time_offset_s;
  j["truth"]["data.datum_offset_m"] = noise.datum_offset_m;
  return j;
}

void WriteTwinData(const std::string& path, const TwinData& twin, nlohmann::json j) {
  const fs::path out(path);
  const fs::path stem = out.parent_path() / out.stem();
  io::CsvTimeSeries track({"time_s", "surge_m", "heave_m", "pitch_rad"});
  for (size_t k = 0; k < twin.track.size(); ++k)
    track.AddRow({twin.track.time_s[k], twin.track.surge_m[k], twin.track.heave_m[k], twin.track.pitch_rad[k]});
  WriteWaveFrames(out, twin.frames);
  track.WriteAtomically(stem.string() + "_track.csv");
  j["data"] = out.filename().string();
  j["track"] = stem.filename().string() + "_track.csv";
  j["frames_written"] = twin.frames.nt();
  j["frames_dropped_without_valid_pixels"] = twin.dropped_frames;
  j["masked_fraction"] = twin.masked_fraction;
  io::WriteJsonAtomically(stem.string() + ".json", j);
}

WaveGaugeSeries SynthesizeGauges(const CaseConfig& truth, const WaveGaugeSeries& layout) {
  ScullModel model(truth);
  const FlowCase& fc = *model.flow_case();
  WaveGaugeSeries out = layout;
  std::fill(out.eta_m.begin(), out.eta_m.end(), 0.0);
  ObservationOperator op(fc.mesh(), fc.step().locator(), out, truth.frame == "boat_fixed", truth.motion.x0_m);
  const ScullRunSummary sum = ObserveScullRun(model, &op);
  if (!sum.ok()) throw std::runtime_error("synthesize gauges: the run failed: " + sum.message);
  for (int k = 0; k < op.num_observations(); ++k)
    out.eta_m[op.frame_of(k) * out.ng() + op.pixel_index()[k][0]] = op.values()[k];
  return out;
}

nlohmann::json ReadTwinTruth(const std::string& waves_path) {
  const fs::path provenance = fs::path(waves_path).replace_extension(".json");
  if (!fs::is_regular_file(provenance)) return nlohmann::json::object();
  std::ifstream in(provenance);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_object() && j.contains("truth") && j["truth"].is_object()) return j["truth"];
  return nlohmann::json::object();
}

}  // namespace rowflow::calibration
