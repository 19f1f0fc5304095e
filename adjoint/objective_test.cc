#include "adjoint/objective.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace rowflow::adjoint {
namespace {

using ::testing::HasSubstr;

TEST(Objective, ParsesOutputsAndWeightedSums) {
  const std::map<std::string, double> out = {
      {"mean_speed_m_s", 6.0}, {"pitch_rms_deg", 0.2}, {"mean_power_W_rower_2", 500.0}};
  EXPECT_EQ(Objective::Parse("mean_speed_m_s").Evaluate(out), 6.0);
  EXPECT_EQ(Objective::Parse("-mean_speed_m_s").Evaluate(out), -6.0);
  EXPECT_DOUBLE_EQ(Objective::Parse(" 2*mean_speed_m_s - 0.5 * pitch_rms_deg").Evaluate(out),
                   12.0 - 0.1);
  EXPECT_EQ(Objective::Parse("mean_speed_m_s").unit(), "m/s");
  EXPECT_EQ(Objective::Parse("mean_power_W_rower_2").unit(), "W");
  EXPECT_EQ(Objective::Parse("mean_speed_m_s + pitch_rms_deg").unit(), "1");
  EXPECT_EQ(OutputUnit("energy_per_distance_J_m"), "J/m");
  EXPECT_EQ(OutputUnit("strokes"), "1");
}

TEST(Objective, ErrorsNameTheProblem) {
  EXPECT_THROW(Objective::Parse(""), std::invalid_argument);
  try {
    Objective::Parse("mean_speed_m_s pitch_rms_deg");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("expected + or - at position 16"));
  }
  EXPECT_THROW(Objective::Parse("2 mean_speed_m_s"), std::invalid_argument);
  try {
    Objective::Parse("speed").Evaluate({{"mean_speed_m_s", 1.0}});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("no output 'speed'"));
    EXPECT_THAT(e.what(), HasSubstr("mean_speed_m_s"));
  }
}

}  // namespace
}  // namespace rowflow::adjoint
