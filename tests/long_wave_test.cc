// Verification 3: linear long waves travel at sqrt(g h). A small Gaussian
// hump splits into two pulses; their peaks are tracked along the channel
// axis. In the boat-fixed frame the water streams past at -V, so the pulses
// travel at -V +- c in the frame (Doppler shift).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "solver/mesh/cell_field_sampler.h"
#include "tests/test_support.h"

namespace rowflow {
namespace {

// Peak position (parabola through the largest sample) of eta along y = 0
// within [x0, x1].
double PeakX(const FlowCase& fc, const FlowState& s, double x0, double x1) {
  CellFieldSampler sampler(fc.mesh(), fc.step().locator());
  const Eigen::VectorXd nodal = sampler.NodalValues(s.eta_m);
  const double ds = 0.02;
  std::vector<double> xs, es;
  for (double x = x0; x <= x1; x += ds) {
    xs.push_back(x);
    es.push_back(sampler.Sample(nodal, {x, 0.0}).value_or(-1e9));
  }
  size_t k = std::max_element(es.begin(), es.end()) - es.begin();
  k = std::clamp<size_t>(k, 1, es.size() - 2);
  const double a = es[k - 1], b = es[k], c = es[k + 1];
  return xs[k] + 0.5 * ds * (a - c) / (a - 2 * b + c);
}

struct PulseSpeeds {
  double forward_m_s, backward_m_s;
};

PulseSpeeds MeasurePulseSpeeds(const std::string& frame, double frame_speed_m_s) {
  const double depth_m = 2.0;
  const std::string toml = fmt::format(R"(
frame = "{}"
[mesh]
x_min_m = -40.0
x_max_m = 40.0
y_min_m = -1.0
y_max_m = 1.0
spacing_m = 0.1
west = "open"
east = "open"
[flow]
depth_m = {}
theta = 0.5
[hull]
enabled = false
[motion]
speed_m_s = {}
[time]
dt_s = 0.01
end_time_s = 1.0
)", frame, depth_m, frame_speed_m_s);
  FlowCase fc(testing::CaseFromToml(toml));
  HullSamples none;
  FlowState s = fc.InitialState(&none);
  testing::SetElevation(fc, &s, [](double x, double) { return 1e-4 * std::exp(-x * x / 2.0); });
  const double c = std::sqrt(9.81 * depth_m);
  const double v = frame == "boat_fixed" ? frame_speed_m_s : 0.0;
  // Track from t = 1 s (pulses separated) to t = 3 s.
  EXPECT_TRUE(testing::Advance(fc, &s, 100));
  const double f1 = PeakX(fc, s, (c - v) * 1.0 - 3, (c - v) * 1.0 + 3);
  const double b1 = PeakX(fc, s, -(c + v) * 1.0 - 3, -(c + v) * 1.0 + 3);
  EXPECT_TRUE(testing::Advance(fc, &s, 200));
  const double f3 = PeakX(fc, s, (c - v) * 3.0 - 3, (c - v) * 3.0 + 3);
  const double b3 = PeakX(fc, s, -(c + v) * 3.0 - 3, -(c + v) * 3.0 + 3);
  return {(f3 - f1) / 2.0, (b3 - b1) / 2.0};
}

TEST(LongWaves, TravelAtSqrtGhWithinOnePercent) {
  const double c = std::sqrt(9.81 * 2.0);  // 4.4294 m/s
  const PulseSpeeds p = MeasurePulseSpeeds("inertial", 0.0);
  EXPECT_NEAR(p.forward_m_s, c, 0.01 * c);
  EXPECT_NEAR(p.backward_m_s, -c, 0.01 * c);
}

TEST(LongWaves, AreDopplerShiftedInTheBoatFixedFrame) {
  const double c = std::sqrt(9.81 * 2.0), v = 2.0;
  const PulseSpeeds p = MeasurePulseSpeeds("boat_fixed", v);
  EXPECT_NEAR(p.forward_m_s, c - v, 0.01 * c);
  EXPECT_NEAR(p.backward_m_s, -c - v, 0.01 * c);
}

}  // namespace
}  // namespace rowflow
