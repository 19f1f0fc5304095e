// Central finite differences of the surge-only quad: an exactly linear
// output gives its slope, the difference converges at second order as the
// step shrinks, steps at a bound are off-centre and flagged, threads do not
// change the numbers.
#include "adjoint/finite_difference.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/test_support.h"

namespace rowflow::adjoint {
namespace {

ForwardModel SurgeOnlyQuad() {
  return ForwardModel(ParseCaseConfig(testing::QuadCrewTables("surge_only", 5.8) +
                                          "[run]\nsteps_per_stroke = 60\nfixed_strokes = 4\n",
                                      "fd.toml"));
}

TEST(FiniteDifferenceGradient, ExactForALinearOutput) {
  const ForwardModel fm = SurgeOnlyQuad();
  FiniteDifferenceOptions o;
  const int k = fm.parameters().IndexOf("oars.target_power_W");
  const GradientResult g = FiniteDifferenceGradient(fm, Objective::Parse("mean_power_W"), {k}, o);
  ASSERT_TRUE(g.ok) << g.message;
  // The handle forces scale with the target, so the mean power is linear
  // through the origin: the slope is power / target (4 rowers, about 4; the
  // discrete mean over 60 steps per stroke differs from the target by 4e-5)
  // and the elasticity 1.
  EXPECT_NEAR(g.entries[0].derivative, g.objective / g.entries[0].value, 1e-9 * 4);
  EXPECT_NEAR(g.entries[0].derivative, 4.0, 1e-3);
  EXPECT_NEAR(g.entries[0].elasticity, 1.0, 1e-9);
  EXPECT_EQ(g.entries[0].unit, "W");
  EXPECT_EQ(g.evaluations, 3);
  EXPECT_EQ(g.fixed_strokes, 4);
}

TEST(FiniteDifferenceGradient, SecondOrderInTheStepAndThreadIndependent) {
  const ForwardModel fm = SurgeOnlyQuad();
  const Objective j = Objective::Parse("mean_speed_m_s");
  // Parameters the surge-only model is smooth in (see adjoint/README.md for
  // the ones it is not yet: mass distribution and timing).
  const std::vector<int> ks = {fm.parameters().IndexOf("drag.form_factor_k"),
                               fm.parameters().IndexOf("oars.target_power_W")};
  std::vector<std::vector<double>> d;  // per step size, per parameter
  for (double step : {4e-2, 2e-2, 1e-2}) {
    FiniteDifferenceOptions o;
    o.relative_step = step;
    const GradientResult g = FiniteDifferenceGradient(fm, j, ks, o);
    ASSERT_TRUE(g.ok) << g.message;
    d.push_back({g.entries[0].derivative, g.entries[1].derivative});
  }
  for (int p = 0; p < 2; ++p) {
    // Richardson: differences of successive estimates shrink by 4.
    const double ratio = (d[0][p] - d[1][p]) / (d[1][p] - d[2][p]);
    EXPECT_NEAR(ratio, 4.0, 0.4) << "parameter " << p << ": " << d[0][p] << " " << d[1][p] << " "
                                 << d[2][p];
  }
  FiniteDifferenceOptions one, two;
  two.threads = 2;
  const GradientResult a = FiniteDifferenceGradient(fm, j, ks, one);
  const GradientResult b = FiniteDifferenceGradient(fm, j, ks, two);
  ASSERT_TRUE(a.ok && b.ok);
  for (int p = 0; p < 2; ++p) EXPECT_EQ(a.entries[p].derivative, b.entries[p].derivative);
  EXPECT_EQ(a.objective, b.objective);
}

TEST(FiniteDifferenceGradient, StepsCutAtABoundAreFlagged) {
  const ForwardModel fm = SurgeOnlyQuad();
  const int k = fm.parameters().IndexOf("boat.ballast_mass_kg");  // 0 kg: at its lower bound
  const GradientResult g =
      FiniteDifferenceGradient(fm, Objective::Parse("mean_speed_m_s"), {k}, {});
  ASSERT_TRUE(g.ok) << g.message;
  EXPECT_TRUE(g.entries[0].one_sided);
  EXPECT_LT(g.entries[0].derivative, 0.0);  // ballast slows the boat
  FiniteDifferenceOptions bad;
  bad.relative_step = 0.5;
  EXPECT_FALSE(FiniteDifferenceGradient(fm, Objective::Parse("mean_speed_m_s"), {k}, bad).ok);
}

}  // namespace
}  // namespace rowflow::adjoint
