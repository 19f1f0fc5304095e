// Verification of the semi-Lagrangian step's numerical damping: a standing
// wave eta = a cos(k x) in a closed basin 4 m long and 1 m deep (k h = pi,
// mode 4), two layers with the non-hydrostatic correction, theta = 0.5 (the
// time discretization of the surface is then non-dissipative, so what the
// wave loses is the advection's), 64 steps per exact period, over 6.3
// periods. The amplitude is the wave's projection on cos(k x); its
// retention per period is exp of the slope of log |a| at its peaks against
// time, in periods.
//
// Targets: with flow.semi_lagrangian = "maccormack" (and continuity's
// explicit flux at the advected velocity, as it must be in a stream,
// flow_options.h), at least 0.99 per
// period at 32 cells per wavelength and 0.93 at 16, the period within
// 0.5 % of the smoothing scheme's (the advection must not move the
// dispersion) and of omega^2 = g k tanh(k h). The smoothing scheme's own figures are printed beside them.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <string>
#include <vector>

#include "tests/test_support.h"

namespace rowflow {
namespace {

constexpr double kLength = 4.0, kWidth = 0.3, kDepth = 1.0, kG = 9.81;
constexpr int kMode = 4;

struct Damping {
  double retention_per_period = 0.0;  // amplitude ratio over one exact period
  double period_s = 0.0;              // from the zero crossings
  int peaks = 0;
};

Damping MeasureDamping(double spacing_m, const std::string& scheme) {
  const double k = kMode * M_PI / kLength;
  const double period = 2 * M_PI / std::sqrt(kG * k * std::tanh(k * kDepth)), dt = period / 64;
  const std::unique_ptr<FlowCase> fc = testing::ClosedChannel(
      kLength, kWidth, spacing_m, kDepth, 0.5, dt,
      fmt::format("num_layers = 2\npressure = \"nonhydrostatic\"\nsemi_lagrangian = \"{}\"\n"
                  "explicit_flux_velocity = \"{}\"\n",
                  scheme, scheme == "maccormack" ? "advected" : "edge"));
  HullSamples none;
  FlowState s = fc->InitialState(&none);
  const double a0 = 1e-4;
  testing::SetElevation(*fc, &s, [&](double x, double) { return a0 * std::cos(k * x); });
  auto amplitude = [&](const FlowState& st) {
    double num = 0, den = 0;
    for (int i = 0; i < fc->mesh().num_cells(); ++i) {
      const double c = std::cos(k * fc->mesh().cell_centroid(i).x()), a = fc->mesh().cell_area_m2(i);
      num += c * a * st.eta_m[i];
      den += c * c * a;
    }
    return num / den;
  };
  // |a| at its local maxima (parabola through the three samples around
  // each), and the zero crossings.
  std::vector<double> peak_t, peak_log_a, crossings;
  double a_prev2 = 0.0, a_prev = amplitude(s), t_prev = 0.0;
  const double a_start = a_prev;
  int n = 0;
  EXPECT_TRUE(testing::Advance(*fc, &s, static_cast<int>(6.3 * 64), [&](const FlowState& st,
                                                                      const StepDiagnostics& d) {
    EXPECT_EQ(d.nonhydrostatic.message, "");
    const double a = amplitude(st);
    if ((a_prev > 0) != (a > 0)) crossings.push_back(t_prev + dt * a_prev / (a_prev - a));
    if (n >= 1 && std::abs(a_prev) > std::abs(a_prev2) && std::abs(a_prev) >= std::abs(a)) {
      const double y0 = std::abs(a_prev2), y1 = std::abs(a_prev), y2 = std::abs(a);
      const double curvature = y0 - 2 * y1 + y2;
      const double shift = curvature < 0 ? 0.5 * (y0 - y2) / curvature : 0.0;
      peak_t.push_back(t_prev + shift * dt);
      peak_log_a.push_back(std::log((y1 - 0.25 * (y0 - y2) * shift) / std::abs(a_start)));
    }
    a_prev2 = a_prev;
    a_prev = a;
    t_prev = st.time_s;
    ++n;
  }));
  Damping out;
  out.peaks = static_cast<int>(peak_t.size());
  if (peak_t.size() >= 2) {
    // Least-squares slope of log |a| through (0, 0) and the peaks.
    double stt = 0.0, sty = 0.0;
    for (size_t i = 0; i < peak_t.size(); ++i) {
      stt += peak_t[i] * peak_t[i];
      sty += peak_t[i] * peak_log_a[i];
    }
    out.retention_per_period = std::exp(sty / stt * period);
  }
  if (crossings.size() >= 3)
    out.period_s = 2.0 * (crossings.back() - crossings.front()) / (crossings.size() - 1);
  return out;
}

TEST(StandingWaveDamping, MacCormackKeepsTheWaveAt16And32CellsPerWavelength) {
  struct Row {
    double cells;
    double target;
  };
  for (const Row row : {Row{32, 0.99}, Row{16, 0.93}}) {
    const double spacing = 2 * kLength / kMode / row.cells;
    const Damping smooth = MeasureDamping(spacing, "smoothing");
    const Damping mac = MeasureDamping(spacing, "maccormack");
    std::printf("%2.0f cells per wavelength: amplitude kept per period %.4f (smoothing), %.4f (maccormack); "
                "periods %.5f and %.5f s (%d and %d peaks)\n",
                row.cells, smooth.retention_per_period, mac.retention_per_period, smooth.period_s, mac.period_s,
                smooth.peaks, mac.peaks);
    ASSERT_GE(mac.peaks, 10);
    EXPECT_GE(mac.retention_per_period, row.target) << row.cells << " cells per wavelength";
    EXPECT_LE(mac.retention_per_period, 1.0 + 1e-3) << "the correction must not amplify";
    EXPECT_GT(mac.retention_per_period, smooth.retention_per_period);
    EXPECT_NEAR(mac.period_s, smooth.period_s, 0.005 * smooth.period_s);
    const double k = kMode * M_PI / kLength;
    const double exact = 2 * M_PI / std::sqrt(kG * k * std::tanh(k * kDepth));
    EXPECT_NEAR(mac.period_s, exact, 0.005 * exact) << "against omega^2 = g k tanh(k h)";
  }
}

}  // namespace
}  // namespace rowflow
