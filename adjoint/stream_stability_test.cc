// The flow step's linear stability about the boat-fixed free stream
// (adjoint/stream_stability.h) at CI size, in a channel 6 m wide between
// walls, open upstream and downstream, 0.3 m triangles:
//  - "scheme": 3 m deep (depth Froude 1.1 at 6 m/s), Delta t 0.02 s
//    (stream Courant 0.80 and 1.07 on the shortest edge at 6 and 8 m/s),
//    theta 0.5, two passes of the elevation solve, 300 tangent steps, the
//    start seeded in the upstream 4 m of a channel long enough that it
//    stays inside: the scheme's own growth. Both semi-Lagrangian schemes,
//    hydrostatic and (at 6 m/s) with the correction step on two layers.
//  - "inflow": 5 m deep (subcritical: waves reach the inflow boundary),
//    Delta t 0.01 s (stream Courant 0.40), theta 0.55, one pass, a 3 m
//    sponge, the start over the whole channel, 600 steps: the open
//    boundaries' modes. MacCormack's correction next to an open boundary
//    grew 1.07 per step here before it was withheld there
//    (flow/semi_lagrangian.h).
// Held to a growth of at most 1 + 1e-6 per step over the last 100 steps.
// MacCormack's round trip with continuity's explicit flux at u^n
// (flow.explicit_flux_velocity = "edge") grows in the hydrostatic step,
// 1.0035 and 1.046 per step in the first setting at 6 and 8 m/s, and is
// held to growing: the witness that this measure sees growth. With the
// correction step it is the other way round: the edge flux is stable, and
// the advected one made the forward step itself blow up at the inflow
// boundary after 4 s (flow_options.h).
#include "adjoint/stream_stability.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>

#include "tests/test_support.h"

namespace rowflow::adjoint {
namespace {

struct StreamCase {
  const char* name;
  double speed_m_s;
  const char* scheme;  // flow.semi_lagrangian[/flow.explicit_flux_velocity]
  const char* pressure;
  bool inflow;  // the "inflow" setting above, else "scheme"
};

void PrintTo(const StreamCase& c, std::ostream* os) { *os << c.name; }

// The frame moves along +x, so the water enters at x_max. In the "scheme"
// setting the channel is long enough that a perturbation started in its
// upstream 4 m is still inside after the warm-up and 300 steps (the
// stream carries it (30 + 300) dt U).
double XMax(const StreamCase& c) {
  return c.inflow ? 42.0 : std::ceil(330 * 0.02 * c.speed_m_s + 6.0) - 4.0;
}

std::string StreamToml(const StreamCase& c) {
  const std::string scheme = c.scheme;
  const size_t slash = scheme.find('/');
  const std::string explicit_flux = slash == std::string::npos ? "edge" : scheme.substr(slash + 1);
  const bool nonhydrostatic = std::string(c.pressure) == "nonhydrostatic";
  return fmt::format(R"(
frame = "boat_fixed"
[mesh]
x_min_m = -4.0
x_max_m = {}
y_min_m = -3.0
y_max_m = 3.0
spacing_m = 0.3
west = "open"
east = "open"
south = "wall"
north = "wall"
[flow]
depth_m = {}
theta = {}
surface_iterations = {}
sponge_width_m = {}
num_layers = {}
pressure = "{}"
semi_lagrangian = "{}"
explicit_flux_velocity = "{}"
[hull]
enabled = false
[motion]
speed_m_s = {}
ramp_time_s = 0.5
[time]
dt_s = {}
end_time_s = 20.0
)",
                     XMax(c), c.inflow ? 5.0 : 3.0, c.inflow ? 0.55 : 0.5, c.inflow ? 1 : 2,
                     c.inflow ? 3.0 : 1.0, nonhydrostatic ? 2 : 1, c.pressure, scheme.substr(0, slash),
                     explicit_flux, c.speed_m_s, c.inflow ? 0.01 : 0.02);
}

class StreamStabilityTest : public ::testing::TestWithParam<StreamCase> {};

TEST_P(StreamStabilityTest, TangentDoesNotGrowAboutTheFreeStream) {
  const StreamCase& c = GetParam();
  FlowCase fc(testing::CaseFromToml(StreamToml(c)));
  ASSERT_GT(fc.FrameVelocity(1.0).x(), 0.0) << "the water must enter at x_max";
  StreamStabilityOptions options;
  options.warmup_steps = c.inflow ? 60 : 30;
  if (c.inflow) {
    options.steps = 600;
  } else {
    options.seed_x_min_m = XMax(c) - 4.0;
    options.seed_x_max_m = XMax(c);
  }
  const StreamStabilitySummary s = MeasureStreamStability(fc, options);
  ASSERT_TRUE(s.ok) << s.message;
  fmt::print("{}: stream Courant {:.3f}, growth per step {:.9f} over the last {} steps (largest single "
             "step {:.6f}), |v_{}| / |v_0| = {:.4g}, peak at ({:.2f}, {:.2f}) m\n",
             c.name, s.stream_courant, s.growth_per_step, options.tail_steps, s.max_step_growth, options.steps,
             s.norm_ratio.back(), s.eta_peak_m.x(), s.eta_peak_m.y());
  if (std::string(c.scheme) == "maccormack") {
    EXPECT_GT(s.growth_per_step, 1.0 + 1e-3);
  } else {
    EXPECT_LE(s.growth_per_step, 1.0 + 1e-6);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Schemes, StreamStabilityTest,
    ::testing::Values(StreamCase{"6 m/s, smoothing", 6.0, "smoothing", "hydrostatic", false},
                      StreamCase{"6 m/s, maccormack, edge flux", 6.0, "maccormack", "hydrostatic", false},
                      StreamCase{"6 m/s, maccormack", 6.0, "maccormack/advected", "hydrostatic", false},
                      StreamCase{"8 m/s, smoothing", 8.0, "smoothing", "hydrostatic", false},
                      StreamCase{"8 m/s, maccormack, edge flux", 8.0, "maccormack", "hydrostatic", false},
                      StreamCase{"8 m/s, maccormack", 8.0, "maccormack/advected", "hydrostatic", false},
                      StreamCase{"6 m/s, smoothing, nonhydrostatic", 6.0, "smoothing", "nonhydrostatic", false},
                      StreamCase{"6 m/s, maccormack, edge flux, nonhydrostatic", 6.0, "maccormack/edge",
                                 "nonhydrostatic", false},
                      StreamCase{"inflow, 6 m/s, smoothing", 6.0, "smoothing", "hydrostatic", true},
                      StreamCase{"inflow, 6 m/s, maccormack", 6.0, "maccormack/advected", "hydrostatic", true}));

}  // namespace
}  // namespace rowflow::adjoint
