#include "optimize/sensitivity/sensitivity_study.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "solver/io/config_reader.h"

namespace rowflow::sensitivity {
namespace {

namespace fs = std::filesystem;

class SensitivityStudyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rowflow_sensitivity_study_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    Write("case.toml", "name = \"c\"\n");
    // What `rowflow calibrate` writes, in part: the friction scale (1 + k) a
    // and the line's b identified, the Chezy coefficient not.
    Write("calibrated.json", R"({"parameters": {
      "drag.friction_scale": {"estimate": 0.0798, "std": 0.0004, "unit": "1"},
      "drag.ittc_b": {"estimate": 2.1, "std": 0.05, "unit": "1"},
      "flow.chezy_m05_s": {"estimate": 200.0, "std": null, "unit": "m^0.5/s"}}})");
  }
  void TearDown() override { fs::remove_all(dir_); }
  void Write(const std::string& name, const std::string& text) { std::ofstream(dir_ / name) << text; }
  std::string Study(const std::string& parameters, const std::string& extra = "") {
    Write("study.toml", "outputs = [\"mean_speed_m_s\"]\n[problem]\ncase = \"case.toml\"\n[ranges]\ncalibrated = "
                        "\"calibrated.json\"\n" +
                            extra + parameters);
    return (dir_ / "study.toml").string();
  }
  // The registry's entries the resolution needs (name, unit, bounds, value).
  std::vector<ParameterSource> Known() const {
    return {{"drag.form_factor_k", "1", 0.0, 0.5, 0.05},
            {"drag.ittc_a", "1", 0.03, 0.15, 0.075},
            {"drag.ittc_b", "1", 1.0, 3.0, 2.0},
            {"flow.chezy_m05_s", "m^0.5/s", 10.0, 200.0, 50.0},
            {"crew.rower_2.phase_offset", "1", -0.25, 0.25, 0.0}};
  }
  fs::path dir_;
};

TEST_F(SensitivityStudyTest, CalibratedParametersTakeTheCalibrationsEstimateAndDeviation) {
  const SensitivityStudy s = ReadSensitivityStudy(Study(R"([[parameters]]
name = "drag.ittc_a"
from = "calibrated"
[[parameters]]
name = "drag.ittc_b"
from = "calibrated"
[[parameters]]
name = "crew.rower_2.phase_offset"
lower = -0.02
upper = 0.02
)"));
  const std::vector<SensitivityParameter> p = ResolveParameters(s, Known());
  ASSERT_EQ(p.size(), 3u);
  // a from the friction scale (1 + k) a, divided by the case's 1 + k.
  EXPECT_EQ(p[0].distribution, Distribution::kNormal);
  EXPECT_DOUBLE_EQ(p[0].mean, 0.0798 / 1.05);
  EXPECT_DOUBLE_EQ(p[0].std, 0.0004 / 1.05);
  EXPECT_DOUBLE_EQ(p[0].lower, 0.0798 / 1.05 - 4 * 0.0004 / 1.05);
  EXPECT_DOUBLE_EQ(p[0].nominal, p[0].mean);
  EXPECT_NE(p[0].source.find("drag.friction_scale"), std::string::npos) << p[0].source;
  EXPECT_DOUBLE_EQ(p[1].mean, 2.1);
  EXPECT_DOUBLE_EQ(p[1].std, 0.05);
  EXPECT_EQ(p[2].distribution, Distribution::kUniform);
  EXPECT_DOUBLE_EQ(p[2].EffectWidth(), 0.04);
  EXPECT_EQ(p[2].source, "study");
}

TEST_F(SensitivityStudyTest, RefusesWhatItCannotUseByName) {
  // A parameter the calibration did not identify has no deviation to take.
  {
    const SensitivityStudy s = ReadSensitivityStudy(Study("[[parameters]]\nname = \"flow.chezy_m05_s\"\nfrom = \"calibrated\"\n"));
    try {
      ResolveParameters(s, Known());
      ADD_FAILURE() << "an unidentified parameter was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("not identified"), std::string::npos) << e.what();
    }
  }
  // Normal ranges are truncated within the registry's bounds; a uniform
  // range outside them is refused.
  {
    const SensitivityStudy s = ReadSensitivityStudy(
        Study("[[parameters]]\nname = \"crew.rower_2.phase_offset\"\nlower = -0.3\nupper = 0.1\n"));
    EXPECT_THROW(ResolveParameters(s, Known()), std::invalid_argument);
  }
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"[[parameters]]\nname = \"drag.ittc_b\"\ndistribution = \"normal\"\nmean = 2.0\n", "std"},
      {"[[parameters]]\nname = \"drag.ittc_b\"\nlower = 2.0\nupper = 1.0\n", "parameters[0].upper"},
      {"[[parameters]]\nname = \"drag.ittc_b\"\ndistribution = \"lognormal\"\n", "lognormal"},
      {"[[parameters]]\nname = \"drag.ittc_b\"\nlower = 1.5\nupper = 2.5\n[[parameters]]\nname = \"drag.ittc_b\"\n"
       "lower = 1.5\nupper = 2.5\n",
       "twice"},
      {"", "parameters"},
  };
  for (const auto& [text, expected] : bad) {
    try {
      ReadSensitivityStudy(Study(text));
      ADD_FAILURE() << "accepted: " << text;
    } catch (const io::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("study.toml"), std::string::npos) << e.what();
    }
  }
  // Unknown tables and keys are named.
  try {
    ReadSensitivityStudy(Study("[[parameters]]\nname = \"drag.ittc_b\"\nlower = 1.5\nupper = 2.5\n", "[sobel]\nx = 1\n"));
    ADD_FAILURE() << "an unknown table was accepted";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sobel"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rowflow::sensitivity
