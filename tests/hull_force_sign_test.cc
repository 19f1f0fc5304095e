// The horizontal pressure force on a hull moving steadily forward opposes
// its motion (wave resistance), in both frames; the printed normal of the
// paper's section 3 would give thrust instead.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include "tests/test_support.h"

namespace rowflow {
namespace {

double MeanSurgeForceOverLastSecond(const std::string& frame) {
  const std::string toml = fmt::format(R"(
frame = "{}"
[mesh]
x_min_m = -12.0
x_max_m = 12.0
y_min_m = -5.0
y_max_m = 5.0
spacing_m = 0.3
west = "open"
east = "open"
south = "open"
north = "open"
[flow]
depth_m = 1.5
sponge_width_m = 1.5
[motion]
x0_m = -4.0
z_m = 0.35
speed_m_s = 2.5
ramp_time_s = 0.5
[time]
dt_s = 0.02
end_time_s = 3.0
)", frame);
  FlowCase fc(testing::CaseFromToml(toml));
  HullSamples samples;
  FlowState s = fc.InitialState(&samples);
  double sum = 0;
  int n = 0;
  EXPECT_TRUE(testing::Advance(fc, &s, 150, [&](const FlowState& st, const StepDiagnostics&) {
    if (st.time_s <= 2.0) return;
    fc.SampleHullAt(st.time_s, &samples);
    sum += fc.Loads(samples, st, st.time_s).force_N.x();
    ++n;
  }));
  return sum / n;
}

TEST(HullForce, WaveResistanceOpposesForwardMotion) {
  const double inertial_N = MeanSurgeForceOverLastSecond("inertial");
  const double boat_N = MeanSurgeForceOverLastSecond("boat_fixed");
  fmt::print("mean surge pressure force: inertial {:.2f} N, boat-fixed {:.2f} N\n", inertial_N,
             boat_N);
  EXPECT_LT(inertial_N, -1.0);
  EXPECT_LT(boat_N, -1.0);
}

}  // namespace
}  // namespace rowflow
