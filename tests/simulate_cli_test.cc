// `rowflow simulate CASE.toml --out DIR`, run as a separate process: bad
// input exits with code 2 and writes nothing; a valid case writes its outputs
// atomically, and the case.toml it writes re-runs the same case.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "optimize/calibration/wave_frames.h"
#include "tests/test_support.h"

#ifndef ROWFLOW_BINARY
#error "ROWFLOW_BINARY (path of the rowflow executable) must be defined by CMake"
#endif

namespace rowflow {
namespace {

namespace fs = std::filesystem;

// A 4 m x 2 m basin at 0.5 m spacing, no hull, three steps of 0.1 s.
constexpr const char* kTinyCase = R"(name = "tiny"

[mesh]
x_min_m = 0.0
x_max_m = 4.0
y_min_m = 0.0
y_max_m = 2.0
spacing_m = 0.5

[hull]
enabled = false

[time]
dt_s = 0.1
end_time_s = 0.3

[output]
probes_m = [[1.0, 1.0], [3.0, 0.5]]
)";

using testing::ReadText;
using testing::WriteText;

using RunResult = testing::CliRun;

// Paths of leftover temporaries ("*.tmp.*") anywhere below dir.
std::vector<std::string> Temporaries(const fs::path& dir) {
  std::vector<std::string> found;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos)
      found.push_back(e.path().string());
  return found;
}

class SimulateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("rowflow_simulate_cli_test_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // Runs `rowflow ARGS...` with stdout and stderr captured.
  RunResult Run(const std::vector<std::string>& args) {
    return testing::RunCli(ROWFLOW_BINARY, args, dir_, "run" + std::to_string(runs_++));
  }

  RunResult Simulate(const fs::path& case_path, const fs::path& out_dir, bool quiet = true) {
    std::vector<std::string> args = {"simulate", case_path.string(), "--out", out_dir.string()};
    if (quiet) args.push_back("--quiet");
    return Run(args);
  }

  fs::path dir_;
  int runs_ = 0;
};

::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

TEST_F(SimulateCli, UnknownKeyExitsWith2AndWritesNothing) {
  const fs::path case_path = dir_ / "typo.toml";
  WriteText(case_path, std::string(kTinyCase) + "\n[flow]\nthetta = 0.6\n");
  const fs::path out = dir_ / "out" / "typo";
  const RunResult r = Simulate(case_path, out, /*quiet=*/false);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(Contains(r.err, "unknown key 'flow.thetta'")) << r.err;
  EXPECT_TRUE(Contains(r.err, "\"theta\"")) << r.err;  // the known keys are listed
  EXPECT_TRUE(Contains(r.err, case_path.string())) << r.err;
  EXPECT_TRUE(Contains(r.err, "nothing was written")) << r.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST_F(SimulateCli, OutOfRangeValueExitsWith2NamingKeyValueAndRange) {
  const fs::path case_path = dir_ / "theta.toml";
  WriteText(case_path, std::string(kTinyCase) + "\n[flow]\ntheta = 1.5\n");
  const fs::path out = dir_ / "out";
  const RunResult r = Simulate(case_path, out);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(Contains(r.err, "flow.theta = 1.5 is out of range [0.5, 1]")) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // A syntax error likewise.
  WriteText(case_path, std::string(kTinyCase) + "\n[flow\n");
  const RunResult s = Simulate(case_path, out);
  EXPECT_EQ(s.exit_code, 2) << s.err;
  EXPECT_TRUE(Contains(s.err, case_path.string() + ":")) << s.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(SimulateCli, MissingCaseFileExitsWith2AndWritesNothing) {
  const fs::path out = dir_ / "out";
  const RunResult r = Simulate(dir_ / "no_such_case.toml", out);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

TEST_F(SimulateCli, TinyValidCaseWritesItsOutputsAndReRunsFromCaseToml) {
  const fs::path case_path = dir_ / "tiny.toml";
  WriteText(case_path, kTinyCase);
  const fs::path out = dir_ / "out";
  const RunResult r = Simulate(case_path, out, /*quiet=*/false);
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_TRUE(Contains(r.out, "wrote " + (out / "summary.json").string())) << r.out;

  ASSERT_TRUE(fs::exists(out / "summary.json"));
  const nlohmann::json j = nlohmann::json::parse(ReadText(out / "summary.json"));
  EXPECT_EQ(j.at("case"), "tiny");
  EXPECT_EQ(j.at("termination"), "completed");
  ASSERT_TRUE(j.contains("outputs"));
  EXPECT_TRUE(j.at("outputs").is_object());
  EXPECT_FALSE(j.at("outputs").empty());
  EXPECT_EQ(j.at("steps"), 3);
  EXPECT_EQ(j.at("options").at("time").at("dt_s").get<double>(), 0.1);
  EXPECT_EQ(j.at("options").at("time").at("end_time_s").get<double>(), 0.3);
  EXPECT_EQ(j.at("options").at("hull").at("enabled"), false);
  EXPECT_EQ(j.at("options").at("mesh").at("spacing_m").get<double>(), 0.5);
  EXPECT_NEAR(j.at("simulated_time_s").get<double>(), 0.3, 1e-12);
  EXPECT_GT(j.at("mesh").at("cells").get<int>(), 0);

  // The other outputs.
  EXPECT_EQ(ReadText(out / "case.toml"), kTinyCase);
  EXPECT_TRUE(fs::exists(out / "fields.pvd"));
  EXPECT_TRUE(fs::exists(out / "fields" / "frame_00000.vtu"));
  ASSERT_TRUE(fs::exists(out / "probes.csv"));
  {
    std::istringstream csv(ReadText(out / "probes.csv"));
    std::string line;
    int lines = 0;
    while (std::getline(csv, line))
      if (!line.empty()) ++lines;
    EXPECT_EQ(lines, 1 + 3);  // header and one row per step
  }
  EXPECT_TRUE(Temporaries(out).empty()) << ::testing::PrintToString(Temporaries(out));

  // OUT/case.toml re-runs the case.
  const fs::path out2 = dir_ / "out2";
  const RunResult again = Simulate(out / "case.toml", out2);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const nlohmann::json j2 = nlohmann::json::parse(ReadText(out2 / "summary.json"));
  EXPECT_EQ(j2.at("steps"), j.at("steps"));
  EXPECT_EQ(j2.at("mesh"), j.at("mesh"));
  nlohmann::json o1 = j.at("options"), o2 = j2.at("options");
  EXPECT_EQ(o2.at("source_path"), (out / "case.toml").string());
  o1.erase("source_path");
  o2.erase("source_path");
  EXPECT_EQ(o2, o1);
  EXPECT_EQ(ReadText(out2 / "case.toml"), kTinyCase);
  EXPECT_TRUE(Temporaries(out2).empty()) << ::testing::PrintToString(Temporaries(out2));

  // Running into an existing output folder replaces the files in place.
  const RunResult third = Simulate(case_path, out);
  ASSERT_EQ(third.exit_code, 0) << third.err;
  EXPECT_EQ(nlohmann::json::parse(ReadText(out / "summary.json")).at("steps"), 3);
  EXPECT_TRUE(Temporaries(out).empty()) << ::testing::PrintToString(Temporaries(out));
}

TEST_F(SimulateCli, TinyCaseWithASmallHull) {
  const fs::path case_path = dir_ / "hull.toml";
  WriteText(case_path, R"(name = "tiny_hull"
[mesh]
x_min_m = -2.0
x_max_m = 2.0
y_min_m = -1.0
y_max_m = 1.0
spacing_m = 0.5
[hull]
length_m = 1.5
breadth_m = 0.6
height_m = 0.3
subgrid_refinement = 2
[motion]
z_m = 0.2
[time]
dt_s = 0.1
end_time_s = 0.3
)");
  const fs::path out = dir_ / "out";
  const RunResult r = Simulate(case_path, out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(ReadText(out / "summary.json"));
  EXPECT_EQ(j.at("steps"), 3);
  EXPECT_EQ(j.at("options").at("hull").at("enabled"), true);
  EXPECT_EQ(j.at("options").at("time").at("dt_s").get<double>(), 0.1);
  EXPECT_TRUE(j.at("outputs").is_object());
  EXPECT_TRUE(Temporaries(out).empty()) << ::testing::PrintToString(Temporaries(out));
}

TEST_F(SimulateCli, TowedWigleyHullWritesItsWaveResistance) {
  // A 1 m Wigley hull towed at 0.5 m/s over a coarse basin for 1 s: the
  // summary's C_w is the mean of resistance.csv over the window, on the
  // design wetted area 0.1488 L^2, and Fr is U / sqrt(g L).
  const fs::path case_path = dir_ / "wigley.toml";
  WriteText(case_path, R"(name = "tiny_wigley"
[mesh]
x_min_m = -1.5
x_max_m = 2.5
y_min_m = -1.0
y_max_m = 1.0
spacing_m = 0.1
[hull]
shape = "wigley"
length_m = 1.0
subgrid_refinement = 2
[motion]
z_m = 0.03125
speed_m_s = 0.5
ramp_time_s = 0.5
[time]
dt_s = 0.05
end_time_s = 1.0
[output.resistance]
enabled = true
average_s = 0.5
)");
  const fs::path out = dir_ / "out";
  const RunResult r = Simulate(case_path, out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(ReadText(out / "summary.json"));
  const nlohmann::json& o = j.at("outputs");
  EXPECT_NEAR(o.at("froude_number").get<double>(), 0.5 / std::sqrt(9.81), 1e-12);
  const double area_m2 = o.at("reference_area_m2").get<double>();
  EXPECT_NEAR(area_m2, 0.1488, 1e-4);
  const std::string csv = ReadText(out / "resistance.csv");
  std::istringstream lines(csv);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "time_s,wave_resistance_N");
  double sum_N = 0.0;
  int rows = 0, averaged = 0;
  while (std::getline(lines, line)) {
    ++rows;
    double t = 0, r_n = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf", &t, &r_n), 2) << line;
    if (t > 0.5 + 1e-9) {
      sum_N += r_n;
      ++averaged;
    }
  }
  EXPECT_EQ(rows, 20);
  ASSERT_EQ(averaged, 10);
  const double mean_N = sum_N / averaged;
  EXPECT_NEAR(o.at("wave_resistance_N").get<double>(), mean_N, 1e-12 * (1 + std::abs(mean_N)));
  EXPECT_NEAR(o.at("wave_resistance_coefficient").get<double>(),
              mean_N / (0.5 * 1000.0 * 0.25 * area_m2), 1e-12);
  EXPECT_EQ(j.at("options").at("hull").at("draft_m").get<double>(), 0.0625);
  EXPECT_FALSE(j.at("options").at("hull").contains("height_m"));
}

TEST_F(SimulateCli, CaseTomlWithARelativeOffsetTableReRuns) {
  // The case refers to its offset table by a path relative to its folder.
  const fs::path folder = dir_ / "case";
  WriteText(folder / "hull.csv",
            "x_m,half_breadth_m,depth_m\n-0.75,0.05,0.05\n0.0,0.3,0.2\n0.75,0.05,0.05\n");
  const std::string text = R"(name = "relative_table"
[mesh]
x_min_m = -2.0
x_max_m = 2.0
y_min_m = -1.0
y_max_m = 1.0
spacing_m = 0.5
[hull]
shape = "offset_table"
offsets_csv = "hull.csv"
subgrid_refinement = 2
[motion]
z_m = 0.1
[time]
dt_s = 0.1
end_time_s = 0.2
)";
  WriteText(folder / "boat.toml", text);
  const fs::path out = dir_ / "out";
  const RunResult r = Simulate(folder / "boat.toml", out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path out2 = dir_ / "out2";
  const RunResult again = Simulate(out / "case.toml", out2);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(nlohmann::json::parse(ReadText(out2 / "summary.json")).at("steps"),
            nlohmann::json::parse(ReadText(out / "summary.json")).at("steps"));
}

// A surge-only quad (no flow field): a stroke takes milliseconds.
const std::string kSurgeOnlyQuad = "name = \"quad_surge_only\"\n" +
                                   testing::QuadCrewTables("surge_only", 5.8) + R"(
[run]
steps_per_stroke = 60
fixed_strokes = 2
average_strokes = 1
)";

TEST_F(SimulateCli, ParametersSetCheckpointAndRestart) {
  const fs::path case_path = dir_ / "quad.toml";
  WriteText(case_path, kSurgeOnlyQuad);
  // The registry, as a table and as JSON.
  const RunResult list = Run({"parameters", case_path.string(), "--json"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  const nlohmann::json reg = nlohmann::json::parse(list.out);
  bool found = false;
  for (const auto& p : reg)
    if (p.at("name") == "crew.rower_2.mass_kg") {
      found = true;
      EXPECT_EQ(p.at("unit"), "kg");
      EXPECT_EQ(p.at("value").get<double>(), 90.0);
    }
  EXPECT_TRUE(found) << list.out;

  // --set: out of bounds is bad input, nothing written.
  const fs::path bad = dir_ / "bad";
  const RunResult r_bad = Run({"simulate", case_path.string(), "--out", bad.string(), "--quiet",
                               "--set", "crew.rower_2.mass_kg=300"});
  EXPECT_EQ(r_bad.exit_code, 2);
  EXPECT_TRUE(Contains(r_bad.err, "crew.rower_2.mass_kg = 300 kg: allowed [45, 120]")) << r_bad.err;
  EXPECT_FALSE(fs::exists(bad));

  // --set with a checkpoint of the final state; case.toml carries the values.
  const fs::path a = dir_ / "a", ckpt = dir_ / "a.ckpt";
  const RunResult r_a =
      Run({"simulate", case_path.string(), "--out", a.string(), "--quiet", "--set",
           "crew.rower_2.mass_kg=80", "--set", "stroke.rate_spm=36", "--checkpoint-out",
           ckpt.string()});
  ASSERT_EQ(r_a.exit_code, 0) << r_a.err;
  ASSERT_TRUE(fs::exists(ckpt));
  const nlohmann::json ja = nlohmann::json::parse(ReadText(a / "summary.json"));
  EXPECT_EQ(ja.at("parameters").at("crew.rower_2.mass_kg").at("value").get<double>(), 80.0);
  EXPECT_EQ(ja.at("parameters").at("stroke.rate_spm").at("value").get<double>(), 36.0);
  EXPECT_DOUBLE_EQ(ja.at("dt_s").get<double>(), 60.0 / 36 / 60);
  const fs::path a2 = dir_ / "a2";
  ASSERT_EQ(Simulate(a / "case.toml", a2).exit_code, 0);
  const nlohmann::json ja2 = nlohmann::json::parse(ReadText(a2 / "summary.json"));
  EXPECT_EQ(ja2.at("outputs"), ja.at("outputs"));
  EXPECT_EQ(ja2.at("parameters"), ja.at("parameters"));

  // --restart continues from the checkpoint: 2 + 2 strokes from the start
  // equal 2 strokes restarted (the last stroke's outputs, bit for bit).
  const fs::path b = dir_ / "b", c = dir_ / "c";
  const RunResult r_b = Run({"simulate", (a / "case.toml").string(), "--out", b.string(),
                             "--quiet", "--restart", ckpt.string()});
  ASSERT_EQ(r_b.exit_code, 0) << r_b.err;
  std::string four = ReadText(a / "case.toml");
  four.replace(four.find("fixed_strokes = 2"), 17, "fixed_strokes = 4");
  WriteText(dir_ / "four.toml", four);
  ASSERT_EQ(Simulate(dir_ / "four.toml", c).exit_code, 0);
  const nlohmann::json jb = nlohmann::json::parse(ReadText(b / "summary.json"));
  const nlohmann::json jc = nlohmann::json::parse(ReadText(c / "summary.json"));
  EXPECT_EQ(jb.at("outputs").at("mean_speed_m_s"), jc.at("outputs").at("mean_speed_m_s"));
  EXPECT_EQ(jb.at("outputs").at("pitch_rms_deg"), jc.at("outputs").at("pitch_rms_deg"));

  // A checkpoint of another time step is refused, naming it.
  const RunResult r_mismatch = Run({"simulate", case_path.string(), "--out", (dir_ / "d").string(),
                                    "--quiet", "--restart", ckpt.string()});
  EXPECT_EQ(r_mismatch.exit_code, 2);
  EXPECT_TRUE(Contains(r_mismatch.err, "time step")) << r_mismatch.err;
  EXPECT_FALSE(fs::exists(dir_ / "d"));
}

TEST_F(SimulateCli, GradientByFiniteDifferences) {
  const fs::path case_path = dir_ / "quad.toml";
  WriteText(case_path, kSurgeOnlyQuad);
  const fs::path out = dir_ / "g";
  const RunResult r = Run({"gradient", case_path.string(), "--objective", "mean_power_W", "--out",
                           out.string(), "--parameters", "oars.target_power_W,drag.form_factor_k",
                           "--threads", "2", "--method", "fd"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadText(out / "gradient.json"));
  EXPECT_EQ(j.at("method"), "fd");
  EXPECT_EQ(j.at("objective_unit"), "W");
  EXPECT_EQ(j.at("evaluations"), 5);
  const auto& p = j.at("parameters").at("oars.target_power_W");
  EXPECT_EQ(p.at("unit"), "W");
  EXPECT_EQ(p.at("derivative_unit"), "W/W");
  EXPECT_NEAR(p.at("elasticity").get<double>(), 1.0, 1e-9);
  // Drag does not change the handle power (it is prescribed).
  EXPECT_NEAR(j.at("parameters").at("drag.form_factor_k").at("derivative").get<double>(), 0.0, 1e-6);
  EXPECT_TRUE(Temporaries(out).empty());

  // The adjoint of the same case (surge-only), checked.
  const RunResult ra = Run({"gradient", case_path.string(), "--objective", "mean_speed_m_s",
                            "--out", (dir_ / "ga").string(), "--check", "--quiet"});
  ASSERT_EQ(ra.exit_code, 0) << ra.err << ra.out;
  const nlohmann::json ja = nlohmann::json::parse(ReadText(dir_ / "ga" / "gradient.json"));
  EXPECT_LT(ja.at("check_largest_relative_error").get<double>(), 1e-4) << ra.out;

  // An objective naming no output, an unknown parameter, a parameter the
  // sweeps do not differentiate named for them: bad input, nothing written.
  for (const std::vector<std::string>& extra :
       {std::vector<std::string>{"--objective", "speed", "--method", "fd"},
        std::vector<std::string>{"--objective", "mean_speed_m_s", "--parameters", "stroke.rate"},
        std::vector<std::string>{"--objective", "mean_speed_m_s", "--parameters",
                                 "stroke.rate_spm"}}) {
    const fs::path bad = dir_ / "bad";
    std::vector<std::string> args = {"gradient", case_path.string(), "--out", bad.string(), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    const RunResult rb = Run(args);
    EXPECT_EQ(rb.exit_code, 2) << extra.back() << ": " << rb.err;
    EXPECT_FALSE(fs::exists(bad)) << extra.back();
  }
}

// One stroke of the CI quad (30 steps), with `flow_keys` added to its
// [flow] table.
std::string OneStrokeCiQuad(const std::string& flow_keys = "") {
  return testing::QuadCrewTables("flow", 5.8) + testing::QuadCiMeshTables() + flow_keys +
         "[run]\nsteps_per_stroke = 30\nfixed_strokes = 1\naverage_strokes = 1\n";
}

// rowflow synthesize: a stroke of the CI quad as earth-fixed stereo video
// (15 Hz, 0.2 m pixels, glare, noise): the frames read back through the
// data reader, the track beside them matches the frame times, the
// provenance says what was done; bad input exits 2 writing nothing.
TEST_F(SimulateCli, SynthesizeWritesVideoDataTheReaderAccepts) {
  const fs::path case_path = dir_ / "syn.toml";
  WriteText(case_path, OneStrokeCiQuad());
  const fs::path out = dir_ / "waves.nc";
  const RunResult r = Run({"synthesize", case_path.string(), "--out", out.string(), "--noise-m", "0.002",
                           "--fov", "-6,6,-2,2", "--pixel-m", "0.2", "--seed", "5", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const calibration::WaveFrames f = calibration::ReadWaveFrames(out);
  EXPECT_EQ(f.frame, "earth_fixed");
  EXPECT_EQ(f.nx(), 60u);
  EXPECT_EQ(f.ny(), 20u);
  EXPECT_EQ(f.standard_deviation_m, 0.002);
  const nlohmann::json j = nlohmann::json::parse(ReadText(dir_ / "waves.json"));
  EXPECT_EQ(j.at("model_steps").get<int>(), 30);
  EXPECT_EQ(j.at("frames_written").get<size_t>(), f.nt());
  EXPECT_GT(f.nt(), 10u);
  for (size_t t = 1; t < f.nt(); ++t) EXPECT_NEAR(f.time_s[t] - f.time_s[t - 1], 1.0 / 15, 1e-9);
  // The hull and the glare are masked; most of the view is water.
  const double masked = j.at("masked_fraction").get<double>();
  EXPECT_GT(masked, 0.01);
  EXPECT_LT(masked, 0.5);
  const std::string track = ReadText(dir_ / "waves_track.csv");
  EXPECT_EQ(track.substr(0, track.find('\n')), "time_s,surge_m,heave_m,pitch_rad");
  EXPECT_EQ(static_cast<size_t>(std::count(track.begin(), track.end(), '\n')), f.nt() + 1);
  // Same seed, same data; the waves are there (well above the noise).
  double largest = 0.0;
  for (double e : f.eta_m)
    if (!std::isnan(e)) largest = std::max(largest, std::abs(e));
  EXPECT_GT(largest, 0.01);

  for (const std::vector<std::string>& bad :
       {std::vector<std::string>{"--fov", "1,2,3"}, {"--frame-rate-hz", "0"}, {"--frame", "camera"}}) {
    std::vector<std::string> a = {"synthesize", case_path.string(), "--out", (dir_ / "bad.nc").string(), "--quiet"};
    a.insert(a.end(), bad.begin(), bad.end());
    const RunResult rb = Run(a);
    EXPECT_EQ(rb.exit_code, 2) << bad[0] << ": " << rb.err;
    EXPECT_FALSE(fs::exists(dir_ / "bad.nc")) << bad[0];
  }
  const RunResult rx = Run({"synthesize", case_path.string(), "--out", (dir_ / "bad.txt").string(), "--quiet"});
  EXPECT_EQ(rx.exit_code, 2);
  EXPECT_NE(rx.err.find("ends in .nc"), std::string::npos) << rx.err;
}

// rowflow calibrate on data from rowflow synthesize (the CI quad, 1 mm
// noise): the friction scale from 1.3x its truth back within two standard
// deviations, calibrated.json with estimate, std and true, a best_case.toml
// that reads back with the estimate; a bad study exits 2 writing nothing.
TEST_F(SimulateCli, CalibrateRecoversTheFrictionScaleFromSynthesizedData) {
  const fs::path case_path = dir_ / "quad.toml";
  WriteText(case_path, OneStrokeCiQuad());
  ASSERT_EQ(Run({"synthesize", case_path.string(), "--out", (dir_ / "waves.nc").string(), "--noise-m", "0.001",
                 "--fov", "-6,6,-2,2", "--pixel-m", "0.25", "--seed", "3", "--quiet"})
                .exit_code,
            0);
  const nlohmann::json syn = nlohmann::json::parse(ReadText(dir_ / "waves.json"));
  const double truth = syn.at("truth").at("drag.friction_scale").get<double>();
  const fs::path study = dir_ / "study.toml";
  WriteText(study, fmt::format(R"(case = "quad.toml"
[data]
waves = "waves.nc"
[[parameters]]
name = "drag.friction_scale"
initial = {}
lower = {}
upper = {}
)",
                               1.3 * truth, 0.5 * truth, 2.0 * truth));
  const fs::path out = dir_ / "cal";
  const RunResult r = Run({"calibrate", study.string(), "--out", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("iteration"), std::string::npos) << r.out;  // progress per iteration
  const nlohmann::json j = nlohmann::json::parse(ReadText(out / "calibrated.json"));
  const nlohmann::json& p = j.at("parameters").at("drag.friction_scale");
  const double est = p.at("estimate").get<double>(), sd = p.at("std").get<double>();
  fmt::print("calibrate: friction scale {:.5e} +- {:.2e}, true {:.5e}; {} iterations, {} forward runs, {} "
             "tangent sweeps\n",
             est, sd, p.at("true").get<double>(), j.at("iterations").get<int>(), j.at("forward_runs").get<int>(),
             j.at("tangent_sweeps").get<int>());
  fmt::print("{}\n", j.at("message").get<std::string>());
  EXPECT_EQ(p.at("true").get<double>(), truth);
  EXPECT_LT(std::abs(est - truth), 2 * sd);
  EXPECT_TRUE(p.at("identified").get<bool>());
  const CaseConfig best = ReadCaseConfig((out / "best_case.toml").string());
  EXPECT_NEAR((1 + best.scull->drag.form_factor_k) * best.scull->drag.ittc_a, est, 1e-12 * est);

  WriteText(dir_ / "bad.toml", "case = \"quad.toml\"\n[data]\nwaves = \"waves.nc\"\n[[parameters]]\nname = "
                               "\"drag.form_factor_k\"\ninitial = 0.1\nlower = 0\nupper = 1\n");
  const RunResult rb = Run({"calibrate", (dir_ / "bad.toml").string(), "--out", (dir_ / "bad").string()});
  EXPECT_EQ(rb.exit_code, 2) << rb.err;
  EXPECT_NE(rb.err.find("\"drag.form_factor_k\" is not one of"), std::string::npos) << rb.err;
  EXPECT_FALSE(fs::exists(dir_ / "bad"));
  // Bounds outside the parameter's physical range (a negative friction).
  WriteText(dir_ / "bad2.toml", "case = \"quad.toml\"\n[data]\nwaves = \"waves.nc\"\n[[parameters]]\nname = "
                                "\"drag.friction_scale\"\ninitial = 0.1\nlower = -1e308\nupper = 0.2\n");
  const RunResult rb2 = Run({"calibrate", (dir_ / "bad2.toml").string(), "--out", (dir_ / "bad2").string()});
  EXPECT_EQ(rb2.exit_code, 2) << rb2.err;
  EXPECT_NE(rb2.err.find("parameters[0] (drag.friction_scale): [lower = -1e+308, upper = 0.2] 1: allowed within "
                         "[0.001, 1] 1"),
            std::string::npos)
      << rb2.err;
  EXPECT_FALSE(fs::exists(dir_ / "bad2"));
}

// A twin study that makes its own data ([synthesis]): the CI quad filmed
// with a 20 ms clock offset and a 2 mm datum offset, its track and two
// wave gauges fitted too, two noise draws. calibrated.json lists every
// parameter with estimate, std and true, the discretization bias predicted
// with the refined case (the model itself here: none), and the draws'
// spread; the report, the modelled frames and the fits are written; bad
// synthesis keys exit 2 naming them.
TEST_F(SimulateCli, CalibrateATwinStudyThatSynthesizesItsData) {
  WriteText(dir_ / "quad.toml", OneStrokeCiQuad());
  const std::string study_text = R"(case = "quad.toml"
refined_case = "quad.toml"
[synthesis]
truth_case = "quad.toml"
time_offset_s = 0.02
datum_offset_m = 0.002
noise_m = 0.001
seed = 4
draws = 2
fov_m = [-6.0, 6.0, -2.0, 2.0]
pixel_m = 0.25
gauge_names = ["g1", "g2"]
gauge_x_m = [0.0, -4.0]
gauge_y_m = [2.5, -2.5]
gauge_rate_hz = 20.0
[[parameters]]
name = "drag.friction_scale"
initial = 0.1
lower = 0.04
upper = 0.2
[[parameters]]
name = "data.time_offset_s"
initial = 0.0
lower = -0.1
upper = 0.1
[[parameters]]
name = "data.datum_offset_m"
initial = 0.0
lower = -0.01
upper = 0.01
)";
  WriteText(dir_ / "twin.toml", study_text);
  const fs::path out = dir_ / "twin";
  const RunResult r = Run({"calibrate", (dir_ / "twin.toml").string(), "--out", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("draw 2 of 2"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadText(out / "calibrated.json"));
  for (const char* name : {"drag.friction_scale", "data.time_offset_s", "data.datum_offset_m"}) {
    const nlohmann::json& p = j.at("parameters").at(name);
    const double est = p.at("estimate").get<double>(), sd = p.at("std").get<double>(), t = p.at("true").get<double>();
    fmt::print("twin study: {:<20} {:.5e} +- {:.2e} (true {:.5e}, {:+.2f} sd)\n", name, est, sd, t, (est - t) / sd);
    EXPECT_LT(std::abs(est - t), 2 * sd) << name;
  }
  EXPECT_EQ(j.at("parameters").at("data.datum_offset_m").at("true").get<double>(), 0.002);
  // The refined case is the model itself here: no discretization bias.
  for (const char* name : {"drag.friction_scale", "data.time_offset_s", "data.datum_offset_m"}) {
    const nlohmann::json& p = j.at("parameters").at(name);
    EXPECT_LT(std::abs(p.at("discretization_bias").get<double>()), 1e-6 * p.at("std").get<double>()) << name;
    // The combined deviation is the noise's and the bias's in quadrature.
    const double sd = p.at("std").get<double>(), b = p.at("discretization_bias").get<double>();
    EXPECT_DOUBLE_EQ(p.at("std_with_discretization").get<double>(), std::hypot(sd, b)) << name;
    EXPECT_DOUBLE_EQ(p.at("error_in_std").get<double>(),
                     (p.at("estimate").get<double>() - p.at("true").get<double>()) / sd)
        << name;
  }
  EXPECT_EQ(j.at("parameters").at("data.time_offset_s").at("unit").get<std::string>(), "s");
  EXPECT_GT(j.at("observations").at("track").get<int>(), 30);
  EXPECT_GT(j.at("observations").at("gauges").get<int>(), 40);
  ASSERT_EQ(j.at("draws").size(), 3u);
  EXPECT_EQ(j.at("draws")[0].at("draws").get<int>(), 2);
  for (const char* f : {"data.nc", "data_track.csv", "data_gauges.csv", "data.json", "modelled.nc", "track_fit.csv",
                        "gauges_fit.csv", "best_case.toml", "report.html", "draws.json"})
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  const calibration::WaveFrames modelled = calibration::ReadWaveFrames(out / "modelled.nc");
  const calibration::WaveFrames data = calibration::ReadWaveFrames(out / "data.nc");
  EXPECT_EQ(modelled.nt(), j.at("modelled_frames_written").get<size_t>());
  EXPECT_LE(modelled.nt(), data.nt());
  EXPECT_GE(modelled.nt() + 2, data.nt());
  EXPECT_NE(ReadText(out / "report.html").find("data:image/png;base64"), std::string::npos);

  for (const auto& [bad, message] : std::vector<std::pair<std::string, std::string>>{
           {"noise_m = 0.001", "noise_m = -1.0"},
           {"draws = 2", "draws = 0"},
           {"gauge_y_m = [2.5, -2.5]", "gauge_y_m = [2.5]"},
           {"truth_case = \"quad.toml\"", "truth_case = \"none.toml\""}}) {
    std::string text = study_text;
    text.replace(text.find(bad), bad.size(), message);
    WriteText(dir_ / "bad_twin.toml", text);
    const RunResult rb = Run({"calibrate", (dir_ / "bad_twin.toml").string(), "--out", (dir_ / "bad").string()});
    EXPECT_EQ(rb.exit_code, 2) << message << ": " << rb.err;
    EXPECT_NE(rb.err.find(message.substr(0, message.find(' '))), std::string::npos) << rb.err;
    EXPECT_FALSE(fs::exists(dir_ / "bad")) << message;
  }
}

// A case with the non-hydrostatic correction (2 layers): the sweeps
// differentiate it, and --check agrees with the differences.
TEST_F(SimulateCli, GradientOfANonHydrostaticCaseByAdjointWithCheck) {
  const fs::path case_path = dir_ / "nh.toml";
  WriteText(case_path, OneStrokeCiQuad("pressure = \"nonhydrostatic\"\nnum_layers = 2\n"));
  const fs::path out = dir_ / "nh_adj";
  const RunResult r = Run({"gradient", case_path.string(), "--objective", "mean_speed_m_s - 0.001*mean_drag_N",
                           "--out", out.string(), "--check", "--quiet", "--parameters", "drag.ittc_a",
                           "drag.form_factor_k", "oars.target_power_W"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadText(out / "gradient.json"));
  EXPECT_EQ(j.at("method"), "adjoint");
  fmt::print("nonhydrostatic case, --check: largest relative error {:.2e}\n",
             j.at("check_largest_relative_error").get<double>());
  EXPECT_LT(j.at("check_largest_relative_error").get<double>(), 1e-4) << r.out;
}

// The adjoint gradient of a coupled flow case and --check: the sweeps'
// parameters, the checkpoint record, and the check's last line.
TEST_F(SimulateCli, GradientByAdjointWithCheck) {
  const fs::path case_path = dir_ / "flow.toml";
  WriteText(case_path, testing::QuadCrewTables("flow", 5.8) + testing::QuadCiMeshTables() + R"(
[run]
steps_per_stroke = 30
fixed_strokes = 1
average_strokes = 1
[gradient]
checkpoint_memory_mb = 1.5
)");
  const fs::path out = dir_ / "adj";
  const RunResult r = Run({"gradient", case_path.string(), "--objective",
                           "mean_speed_m_s - 0.001*mean_drag_N", "--out", out.string(), "--check"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadText(out / "gradient.json"));
  EXPECT_EQ(j.at("method"), "adjoint");
  for (const char* name : {"drag.ittc_a", "drag.ittc_b", "drag.form_factor_k", "oars.target_power_W"})
    EXPECT_TRUE(j.at("parameters").contains(name)) << name;
  EXPECT_FALSE(j.at("parameters").contains("stroke.rate_spm"));
  EXPECT_FALSE(j.at("not_differentiated_by_sweeps").empty());
  // 1.5 MB of checkpoints holds a few states of 30: recomputation.
  EXPECT_LT(j.at("checkpoints").at("budget_states").get<int>(), 30);
  EXPECT_GT(j.at("checkpoints").at("recompute_factor").get<double>(), 1.0);
  const std::string last = r.out.substr(r.out.rfind("largest relative error"));
  fmt::print("{}", last);
  EXPECT_LT(j.at("check_largest_relative_error").get<double>(), 1e-4) << r.out;
  EXPECT_TRUE(Temporaries(out).empty());

  // From a stored state (the end of a one-stroke run).
  const fs::path ckpt = dir_ / "state.ckpt";
  ASSERT_EQ(Run({"simulate", case_path.string(), "--out", (dir_ / "sim").string(), "--quiet",
                 "--checkpoint-out", ckpt.string()})
                .exit_code,
            0);
  const fs::path out2 = dir_ / "adj2";
  const RunResult r2 = Run({"gradient", case_path.string(), "--objective",
                            "mean_speed_m_s - 0.001*mean_drag_N", "--out", out2.string(), "--check",
                            "--quiet", "--start", ckpt.string()});
  ASSERT_EQ(r2.exit_code, 0) << r2.err << r2.out;
  const nlohmann::json j2 = nlohmann::json::parse(ReadText(out2 / "gradient.json"));
  EXPECT_EQ(j2.at("start"), ckpt.string());
  // From a stored state the crew's parameters are differentiated too.
  for (const char* name : {"crew.rower_1.mass_kg", "crew.rower_2.phase_offset",
                           "stroke.drive_fraction", "boat.center_of_mass_x_m"})
    EXPECT_TRUE(j2.at("parameters").contains(name)) << name;
  // Tangent and adjoint agree to round-off everywhere; the differences
  // agree to 1e-4 for the constants. For the crew's parameters the CLI's
  // differences (relative step 1e-4 of each range) move the
  // characteristics' cells and the hull's samples inside the step on this
  // coarse case (measured 1e-6 to 4e-3, drive_trunk_start the worst): their
  // verification against differences is adjoint/scull_sweep_test's, at
  // steps the differences resolve (agreement 4e-8 to 6e-7).
  int crew = 0;
  for (const auto& [name, c] : j2.at("check").items()) {
    EXPECT_LT(c.at("tangent_relative_error").get<double>(), 1e-10) << name;
    const bool constant = name.rfind("drag.", 0) == 0 || name.rfind("oars.", 0) == 0 ||
                          name.rfind("flow.", 0) == 0;
    if (constant) {
      EXPECT_LT(c.at("fd_relative_error").get<double>(), 1e-4) << name;
    }
    crew += !constant;
  }
  EXPECT_GE(crew, 20);
  // Another start, another run of the same objective.
  EXPECT_GT(std::abs(j2.at("value").get<double>() - j.at("value").get<double>()), 1e-6);
}

}  // namespace
}  // namespace rowflow
