// Invariant of the boat-fixed frame (paper section 4.4): with no hull, the
// undisturbed water streaming through the frame while the frame accelerates
// from rest to 6 m/s (supercritical at the downstream boundary) stays
// undisturbed: no elevation, and the velocity equals -V(t) everywhere.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "tests/test_support.h"

namespace rowflow {
namespace {

TEST(FreeStream, IsPreservedWhileTheFrameAccelerates) {
  for (int layers : {1, 3}) {
    const std::string toml = fmt::format(R"(
frame = "boat_fixed"
[mesh]
x_min_m = -10.0
x_max_m = 5.0
y_min_m = -5.0
y_max_m = 5.0
spacing_m = 0.3
west = "open"
east = "open"
south = "open"
north = "open"
[flow]
depth_m = 3.0
num_layers = {}
chezy_m05_s = 40.0
sponge_width_m = 1.0
[hull]
enabled = false
[motion]
speed_m_s = 6.0
ramp_time_s = 1.0
[time]
dt_s = 0.02
end_time_s = 2.0
)", layers);
    FlowCase fc(testing::CaseFromToml(toml));
    HullSamples none;
    FlowState s = fc.InitialState(&none);
    ASSERT_TRUE(testing::Advance(fc, &s, 100));
    EXPECT_LT(s.eta_m.cwiseAbs().maxCoeff(), 1e-10) << layers << " layers";
    double max_dev = 0;
    for (int j = 0; j < fc.mesh().num_edges(); ++j) {
      if (fc.mesh().is_boundary_edge(j) &&
          fc.mesh().edge_boundary_kind(j) == BoundaryKind::kWall)
        continue;
      const double expected = -6.0 * fc.mesh().edge_normal(j).x();
      for (int k = 0; k < layers; ++k)
        max_dev = std::max(max_dev, std::abs(s.u_m_s(k, j) - expected));
    }
    EXPECT_LT(max_dev, 1e-9) << layers << " layers";
  }
}

}  // namespace
}  // namespace rowflow
