// Verification 3: the seiche of a closed rectangular basin. The first
// longitudinal mode eta = a cos(pi x / L) of the linear long-wave equations
// has period T = 2 L / sqrt(g h). Measured from the zero crossings of the
// basin-end elevation over several periods.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>

#include "tests/test_support.h"

namespace rowflow {
namespace {

double MeasureSeichePeriod(double spacing_m, double dt_s, double theta, int periods) {
  const double length_m = 20.0, depth_m = 3.0, g = 9.81;
  const std::unique_ptr<FlowCase> channel =
      testing::ClosedChannel(length_m, 2.0, spacing_m, depth_m, theta, dt_s);
  FlowCase& fc = *channel;
  HullSamples none;
  FlowState s = fc.InitialState(&none);
  const double a = 1e-3;
  testing::SetElevation(fc, &s, [&](double x, double) { return a * std::cos(M_PI * x / length_m); });
  // Projection of eta on the mode cos(pi x / L) over the basin.
  auto mode = [&](const FlowState& st) {
    double num = 0, den = 0;
    for (int i = 0; i < fc.mesh().num_cells(); ++i) {
      const double x = fc.mesh().cell_centroid(i).x();
      const double w = std::cos(M_PI * x / length_m) * fc.mesh().cell_area_m2(i);
      num += w * st.eta_m[i];
      den += w * std::cos(M_PI * x / length_m);
    }
    return num / den;
  };
  const double period_exact = 2 * length_m / std::sqrt(g * depth_m);
  const int steps = static_cast<int>(std::ceil((periods + 0.3) * period_exact / dt_s));
  std::vector<double> crossings;
  double prev = mode(s), t_prev = 0;
  EXPECT_TRUE(testing::Advance(fc, &s, steps, [&](const FlowState& st, const StepDiagnostics&) {
    const double v = mode(st);
    if ((prev > 0) != (v > 0)) crossings.push_back(t_prev + dt_s * prev / (prev - v));
    prev = v;
    t_prev = st.time_s;
  }));
  if (crossings.size() < 3) return 0.0;
  // Two zero crossings per period.
  return 2.0 * (crossings.back() - crossings.front()) / (crossings.size() - 1);
}

TEST(Seiche, PeriodMatchesTheLongWaveValueWithinHalfAPercent) {
  const double period_exact_s = 2 * 20.0 / std::sqrt(9.81 * 3.0);  // 7.3733 s
  const double period_s = MeasureSeichePeriod(0.25, 0.05, 0.5, 3);
  EXPECT_NEAR(period_s, period_exact_s, 0.005 * period_exact_s)
      << "measured " << period_s << " s, exact " << period_exact_s << " s";
}

}  // namespace
}  // namespace rowflow
