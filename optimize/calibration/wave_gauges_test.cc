// Wave gauges (optimize/calibration/wave_gauges.h): the CSV round trip and
// its checks; the observation operator on gauges reproduces the
// synthesized series; a calibration with gauges beside the frames.
#include "optimize/calibration/wave_gauges.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "optimize/calibration/calibration_test_support.h"
#include "optimize/calibration/twin_data.h"
#include "optimize/calibration/wave_calibration.h"
#include "tests/test_support.h"

namespace rowflow::calibration {
namespace {

const auto Write = testing::WriteTempFile;

std::string ErrorOf(const std::string& path, const std::vector<WaveGauge>& g, const std::string& frame) {
  try {
    ReadWaveGauges(path, g, frame);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(WaveGauges, RoundTripAndRefusals) {
  WaveGaugeSeries s;
  s.gauges = {{"east", 1.0, 2.0}, {"west", -1.0, 2.0}};
  s.time_s = {0.0, 0.05, 0.1};
  s.eta_m = {0.001, -0.002, 0.003, 0.0, 0.0125, -0.5};
  const std::string path = (std::filesystem::temp_directory_path() / "rowflow_gauges_rt.csv").string();
  WriteWaveGauges(path, s);
  const WaveGaugeSeries r = ReadWaveGauges(path, s.gauges, "earth_fixed");
  EXPECT_EQ(r.time_s, s.time_s);
  EXPECT_EQ(r.eta_m, s.eta_m);
  EXPECT_NE(ErrorOf(path, {{"north", 0, 0}}, "earth_fixed").find("column north: missing in the header"),
            std::string::npos);
  EXPECT_NE(ErrorOf(path, {{"east", 0, 0}, {"east", 1, 1}}, "earth_fixed").find("gauge east is named twice"),
            std::string::npos);
  EXPECT_NE(ErrorOf(path, s.gauges, "camera").find("\"camera\" is not one of earth_fixed, boat_fixed"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Write("rowflow_gauges_back.csv", "time_s,east\n0.1,0\n0.1,0\n"), {{"east", 0, 0}}, "earth_fixed")
                .find(":3: column time_s"),
            std::string::npos);
  EXPECT_NE(ErrorOf(path, {}, "earth_fixed").find("no gauges named"), std::string::npos);
}

// A gauge without a value at some time (NaN in the series) is written so
// that it reads back as no value; empty cells and "NaN" read the same, an
// infinity or text does not.
TEST(WaveGauges, MissingValuesRoundTrip) {
  WaveGaugeSeries s;
  s.gauges = {{"east", 1.0, 2.0}, {"west", -1.0, 2.0}};
  s.time_s = {0.0, 0.05, 0.1};
  s.eta_m = {0.001, std::nan(""), 0.003, 0.0, std::nan(""), -0.5};
  const std::string path = (std::filesystem::temp_directory_path() / "rowflow_gauges_missing.csv").string();
  WriteWaveGauges(path, s);
  const WaveGaugeSeries r = ReadWaveGauges(path, s.gauges, "earth_fixed");
  ASSERT_EQ(r.eta_m.size(), s.eta_m.size());
  for (size_t k = 0; k < s.eta_m.size(); ++k) {
    if (std::isnan(s.eta_m[k])) {
      EXPECT_TRUE(std::isnan(r.eta_m[k])) << k;
    } else {
      EXPECT_EQ(r.eta_m[k], s.eta_m[k]) << k;
    }
  }
  const WaveGaugeSeries e = ReadWaveGauges(Write("rowflow_gauges_empty.csv", "time_s,east,west\n0,,1\n1,NaN,2\n"),
                                           s.gauges, "earth_fixed");
  EXPECT_TRUE(std::isnan(e.eta_m[0]) && std::isnan(e.eta_m[2]));
  EXPECT_EQ(e.eta_m[3], 2.0);
  EXPECT_NE(ErrorOf(Write("rowflow_gauges_inf.csv", "time_s,east,west\n0,inf,1\n1,0,2\n"), s.gauges, "earth_fixed")
                .find(":2: column east: \"inf\" is not a finite number"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Write("rowflow_gauges_time.csv", "time_s,east,west\n,0,1\n1,0,2\n"), s.gauges, "earth_fixed")
                .find(":2: column time_s"),
            std::string::npos)
      << "the time column has no missing values";
}

// Two gauges beside the CI quad's track, earth-fixed, 20 Hz, synthesized
// through the observation operator; with 1 mm of noise they join the
// frames in the fit, which recovers the friction scale within two
// standard deviations and gives the model's series back in the gauges'
// layout, masked where the data are.
TEST(WaveGauges, SynthesizedAndFittedBesideTheFrames) {
  const CaseConfig truth = testing::CiQuadDerivativeCase(true);
  WaveGaugeSeries layout;
  layout.gauges = {{"g1", 0.0, 2.5}, {"g2", -4.0, -2.5}};
  for (int k = 0; k <= 30; ++k) layout.time_s.push_back(0.05 * k);
  layout.eta_m.assign(layout.nt() * layout.ng(), 0.0);
  const WaveGaugeSeries clean = SynthesizeGauges(truth, layout);
  int valid = 0;
  double largest = 0;
  for (double v : clean.eta_m)
    if (!std::isnan(v)) {
      ++valid;
      largest = std::max(largest, std::abs(v));
    }
  EXPECT_GT(valid, 40);
  EXPECT_GT(largest, 1e-3);  // the gauges see the waves

  const SynthesizedVideo film = SynthesizeScullVideo(truth, testing::CiQuadView());
  TwinNoise noise;
  noise.waves_m = 0.001;
  noise.seed = 8;
  const TwinData twin = MakeTwinData(film, noise);
  GaugeData gauges{clean, 0.001};
  AddGaugeNoise(&gauges.series, 0.001, 8);
  const double f0 = CalibrationParameterValue(truth, "drag.friction_scale");
  CalibrationOptions o;
  o.progress = false;
  const CalibrationResult r =
      CalibrateWaves(truth, twin.frames, {{"drag.friction_scale", 1.3 * f0, 0.5 * f0, 2.0 * f0}}, o, nullptr, &gauges);
  ASSERT_TRUE(r.ok) << r.message;
  fmt::print("{} gauge and {} wave observations: friction scale {:.5e} +- {:.2e} (true {:.5e}, {:+.2f} sd)\n",
             r.gauge_observations, r.wave_observations, r.estimate[0], r.standard_deviation[0], f0,
             (r.estimate[0] - f0) / r.standard_deviation[0]);
  EXPECT_EQ(r.gauge_observations, valid);
  EXPECT_LT(std::abs(r.estimate[0] - f0), 2 * r.standard_deviation[0]);
  // The calibrated model's series: the clean truth moved by the estimate's
  // error (a 1.3 sd change of the friction scale: micrometres), NaN where
  // the data are.
  ASSERT_EQ(r.modelled_gauges.eta_m.size(), clean.eta_m.size());
  double rms = 0;
  for (size_t k = 0; k < clean.eta_m.size(); ++k) {
    EXPECT_EQ(std::isnan(r.modelled_gauges.eta_m[k]), std::isnan(clean.eta_m[k])) << k;
    if (!std::isnan(clean.eta_m[k])) rms += std::pow(r.modelled_gauges.eta_m[k] - clean.eta_m[k], 2) / valid;
  }
  fmt::print("modelled gauges against the clean truth: rms {:.2e} m\n", std::sqrt(rms));
  EXPECT_LT(std::sqrt(rms), 2e-5);
}

}  // namespace
}  // namespace rowflow::calibration
