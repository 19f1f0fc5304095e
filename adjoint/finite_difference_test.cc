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

// Richardson check: successive differences of the estimates at steps s,
// s/2, s/4 shrink by 4 (second order).
void ExpectSecondOrder(const ForwardModel& fm, const Objective& j, const std::string& name,
                       double step) {
  const int k = fm.parameters().IndexOf(name);
  std::vector<double> d;
  for (double s : {step, step / 2, step / 4}) {
    FiniteDifferenceOptions o;
    o.relative_step = s;
    const GradientResult g = FiniteDifferenceGradient(fm, j, {k}, o);
    ASSERT_TRUE(g.ok) << g.message;
    d.push_back(g.entries[0].derivative);
  }
  EXPECT_NEAR((d[0] - d[1]) / (d[1] - d[2]), 4.0, 0.4)
      << name << ": " << d[0] << " " << d[1] << " " << d[2];
}

TEST(FiniteDifferenceGradient, SecondOrderInTheStepAndThreadIndependent) {
  const ForwardModel fm = SurgeOnlyQuad();
  const Objective j = Objective::Parse("mean_speed_m_s");
  // Steps relative to each range. The mass distribution enters through the
  // smoothed column hydrostatics, smooth but rippled on the scale of a
  // column's transition (about 2 kg of crew mass): its steps stay below
  // that (adjoint/README.md).
  ExpectSecondOrder(fm, j, "drag.form_factor_k", 4e-2);
  ExpectSecondOrder(fm, j, "oars.target_power_W", 4e-2);
  ExpectSecondOrder(fm, j, "stroke.trunk_angle_finish_deg", 4e-2);
  ExpectSecondOrder(fm, j, "crew.rower_2.mass_kg", 2e-3);
  // Timing: smooth since the builtin force curve is C2 at its ends.
  ExpectSecondOrder(fm, j, "stroke.drive_fraction", 4e-3);
  ExpectSecondOrder(fm, j, "crew.rower_3.phase_offset", 4e-3);
  const std::vector<int> ks = {fm.parameters().IndexOf("drag.form_factor_k"),
                               fm.parameters().IndexOf("crew.rower_2.mass_kg")};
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
