// Verification 7: a long-wave packet leaving through the radiation (Flather)
// boundary. A right-going Gaussian pulse (eta = a G, u = sqrt(g / h) eta in
// the direction of travel) crosses a channel of walls along its sides and
// leaves through the open east end; the reflection coefficient is the
// largest |eta| left in the channel once the pulse has gone, over a.
// Oblique incidence is measured by benchmarks/radiation_reflection (too
// large a basin for the test suite).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "tests/test_support.h"

namespace rowflow {
namespace {

double NormalIncidenceReflection(double sponge_width_m) {
  const std::string toml = fmt::format(R"(
[mesh]
x_min_m = 0.0
x_max_m = 40.0
y_min_m = 0.0
y_max_m = 2.0
spacing_m = 0.2
east = "open"
[flow]
depth_m = 2.0
theta = 0.55
sponge_width_m = {}
sponge_rate_per_s = 2.0
[hull]
enabled = false
[time]
dt_s = 0.02
end_time_s = 1.0
)", sponge_width_m);
  FlowCase fc(testing::CaseFromToml(toml));
  HullSamples none;
  FlowState s = fc.InitialState(&none);
  const double a = 0.01;
  testing::SetPlanePulse(fc, &s, {20.0, 0.0}, {1.0, 0.0}, a, 1.5);
  // The pulse reaches x = 40 after ~4.5 s and is gone by ~6 s; a reflection
  // would be back near x = 25 at 8 s.
  EXPECT_TRUE(testing::Advance(fc, &s, 400));
  return s.eta_m.cwiseAbs().maxCoeff() / a;
}

TEST(Radiation, NormalIncidenceReflectsLessThanFivePercent) {
  const double with_sponge = NormalIncidenceReflection(4.0);
  const double without = NormalIncidenceReflection(0.0);
  fmt::print("normal incidence reflection: {:.4f} with a 4 m sponge, {:.4f} without\n",
             with_sponge, without);
  EXPECT_LT(with_sponge, 0.05);
  EXPECT_LT(without, 0.05);
}

}  // namespace
}  // namespace rowflow
