#include "optimize/calibration/wave_gauges.h"

#include <fmt/format.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "solver/io/csv_reader.h"
#include "solver/io/csv_writer.h"

namespace rowflow::calibration {

WaveGaugeSeries ReadWaveGauges(const std::string& path, const std::vector<WaveGauge>& gauges,
                               const std::string& frame) {
  if (frame != "earth_fixed" && frame != "boat_fixed")
    throw std::invalid_argument(fmt::format("{}: gauges' frame \"{}\" is not one of earth_fixed, boat_fixed", path, frame));
  if (gauges.empty()) throw std::invalid_argument(fmt::format("{}: no gauges named", path));
  std::vector<std::string> columns = {"time_s"};
  for (const WaveGauge& g : gauges) {
    if (g.name.empty() || g.name == "time_s")
      throw std::invalid_argument(fmt::format("{}: gauge name \"{}\" is not allowed", path, g.name));
    for (const std::string& c : columns)
      if (c == g.name) throw std::invalid_argument(fmt::format("{}: gauge {} is named twice", path, g.name));
    if (!std::isfinite(g.x_m) || !std::isfinite(g.y_m))
      throw std::invalid_argument(fmt::format("{}: gauge {} has a non-finite position", path, g.name));
    columns.push_back(g.name);
  }
  // A gauge's empty, "nan" or "NaN" cell: no value at that time (as
  // WriteWaveGauges writes it).
  const io::CsvColumns t = io::ReadCsvColumns(path, columns, "the wave gauges", 2,
                                              std::vector<std::string>(columns.begin() + 1, columns.end()));
  t.RequireIncreasing("time_s");
  WaveGaugeSeries s;
  s.frame = frame;
  s.gauges = gauges;
  s.time_s = t["time_s"];
  for (int r = 0; r < t.num_rows(); ++r)
    for (const WaveGauge& g : gauges) s.eta_m.push_back(t[g.name][r]);
  return s;
}

void WriteWaveGauges(const std::filesystem::path& path, const WaveGaugeSeries& s) {
  std::vector<std::string> columns = {"time_s"};
  for (const WaveGauge& g : s.gauges) columns.push_back(g.name);
  io::CsvTimeSeries out(columns);
  for (size_t t = 0; t < s.nt(); ++t) {
    std::vector<double> row = {s.time_s[t]};
    for (size_t g = 0; g < s.ng(); ++g) row.push_back(s.eta_m[t * s.ng() + g]);
    out.AddRow(row);
  }
  out.WriteAtomically(path);
}

void AddGaugeNoise(WaveGaugeSeries* s, double noise_m, std::uint64_t seed) {
  if (!(noise_m > 0)) return;
  std::mt19937_64 rng(seed * 0x9e3779b97f4a7c15ULL + 11);
  std::normal_distribution<double> noise(0.0, noise_m);
  for (double& v : s->eta_m)
    if (!std::isnan(v)) v += noise(rng);
}

}  // namespace rowflow::calibration
