// The compact scheme's semi-discrete dispersion (flow/layer_dispersion.h):
// the one-layer closed form, convergence with layers to the exact relation,
// and the figures the options' documentation quotes.
#include "solver/flow/layer_dispersion.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rowflow {
namespace {

TEST(LayerDispersion, OneLayerIsTheKellerBoxClosedForm) {
  // omega^2 h / (g (kh)^2) = 1 / (1 + (kh)^2 / 4).
  for (double kh : {0.1, 0.5, 1.0, 2.0, M_PI, 5.0}) {
    const double closed = std::sqrt((1.0 / (1.0 + kh * kh / 4)) / (std::tanh(kh) / kh));
    EXPECT_NEAR(CompactLayersPhaseSpeedRatio(kh, 1), closed, 1e-13) << "kh " << kh;
  }
}

TEST(LayerDispersion, ErrorFallsWithLayersAndTwoLayersStayWithinTheQuotedFigure) {
  double worst[5] = {0, 0, 0, 0, 0};
  for (int n = 1; n <= 4; ++n)
    for (double kh = 0.05; kh <= 5.0; kh += 0.05)
      worst[n] = std::max(worst[n], std::abs(CompactLayersPhaseSpeedRatio(kh, n) - 1.0));
  std::printf("largest phase-speed error for kh <= 5: 1 layer %.2f %%, 2: %.2f %%, 3: %.2f %%, 4: %.2f %%\n",
              100 * worst[1], 100 * worst[2], 100 * worst[3], 100 * worst[4]);
  EXPECT_GT(worst[1], worst[2]);
  EXPECT_GT(worst[2], worst[3]);
  EXPECT_GT(worst[3], worst[4]);
  EXPECT_LT(worst[2], 0.0072);  // flow_options.h: 0.71 %
  EXPECT_LT(worst[3], 0.0032);  // nonhydrostatic_correction.h: 0.31 %
  // Long waves: every model tends to the shallow-water speed.
  for (int n = 1; n <= 4; ++n) EXPECT_NEAR(CompactLayersPhaseSpeedRatio(1e-3, n), 1.0, 1e-6);
}

}  // namespace
}  // namespace rowflow
