// Morris screening: the trajectories' structure (one coordinate per step by
// +-Delta, each once, on the grid), determinism, exact elementary effects
// of linear and bilinear functions, the Ishigami function with a dummy
// parameter, failed points dropping their two effects, the survivors'
// rule, bad options refused.
#include "optimize/sensitivity/morris.h"
#include "optimize/sensitivity/sensitivity_test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <set>

namespace rowflow::sensitivity {
namespace {

using std::numbers::pi;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

using testing::Evaluate;

MorrisEffect Effect(double mu_star) {
  MorrisEffect e;
  e.mu_star = mu_star;
  return e;
}

TEST(MorrisOptionsTest, RejectsBadValuesNamingFieldAndValue) {
  std::string error;
  EXPECT_TRUE(MorrisOptions{}.IsValid(&error));
  struct Case {
    MorrisOptions options;
    const char* field;
    const char* value;
  };
  MorrisOptions one, odd, zero;
  one.trajectories = 1;
  odd.levels = 5;
  zero.levels = 0;
  for (const Case& c : {Case{one, "trajectories", "1"}, Case{odd, "levels", "5"}, Case{zero, "levels", "0"}}) {
    error.clear();
    EXPECT_FALSE(c.options.IsValid(&error)) << c.field;
    EXPECT_NE(error.find(c.field), std::string::npos) << error;
    EXPECT_NE(error.find(std::string("= ") + c.value), std::string::npos) << error;
    EXPECT_NE(error.find("allowed"), std::string::npos) << error;
  }
  EXPECT_THROW(MorrisDesign::Create(3, odd), std::invalid_argument);
  EXPECT_THROW(MorrisDesign::Create(0, MorrisOptions{}), std::invalid_argument);
}

TEST(MorrisDesignTest, OneCoordinatePerStepByDeltaEachOnceOnTheGrid) {
  for (const auto& [k, p] : {std::pair{1, 2}, std::pair{3, 4}, std::pair{6, 6}, std::pair{10, 8}}) {
    MorrisOptions options;
    options.levels = p;
    options.trajectories = 20;
    const MorrisDesign d = MorrisDesign::Create(k, options);
    const double delta = p / (2.0 * (p - 1));
    ASSERT_EQ(d.delta, delta);
    const Eigen::MatrixXd x = d.Points();
    ASSERT_EQ(x.rows(), 20 * (k + 1));
    ASSERT_EQ(x.cols(), k);
    EXPECT_GE(x.minCoeff(), 0.0);
    EXPECT_LE(x.maxCoeff(), 1.0);
    EXPECT_GE(d.grid_levels.minCoeff(), 0);
    EXPECT_LE(d.grid_levels.maxCoeff(), p - 1);
    for (int r = 0; r < x.rows(); ++r)
      for (int c = 0; c < k; ++c) {
        const double level = x(r, c) * (p - 1);
        EXPECT_NEAR(level, std::round(level), 1e-12) << "off the grid";
      }
    for (int t = 0; t < d.trajectories; ++t) {
      std::set<int> moved;
      for (int s = 0; s < k; ++s) {
        const Eigen::VectorXd step = x.row(d.PointRow(t, s + 1)) - x.row(d.PointRow(t, s));
        const int i = d.step_parameter[d.StepIndex(t, s)];
        moved.insert(i);
        EXPECT_EQ(std::abs(d.step_delta[d.StepIndex(t, s)]), delta);
        for (int c = 0; c < k; ++c) {
          if (c == i)
            EXPECT_NEAR(step[c], d.step_delta[d.StepIndex(t, s)], 1e-15);
          else
            EXPECT_EQ(step[c], 0.0) << "coordinate " << c << " moved with " << i;
        }
      }
      EXPECT_EQ(moved.size(), static_cast<size_t>(k)) << "trajectory " << t;
    }
  }
}

TEST(MorrisDesignTest, SameSeedSameBitsOtherSeedOtherDesign) {
  MorrisOptions options;
  options.trajectories = 8;
  const MorrisDesign a = MorrisDesign::Create(5, options), b = MorrisDesign::Create(5, options);
  EXPECT_TRUE(a.grid_levels == b.grid_levels);
  EXPECT_EQ(a.step_parameter, b.step_parameter);
  EXPECT_EQ(a.step_delta, b.step_delta);
  const Eigen::MatrixXd pa = a.Points(), pb = b.Points();
  EXPECT_EQ(std::memcmp(pa.data(), pb.data(), sizeof(double) * pa.size()), 0);
  options.seed = 2;
  const MorrisDesign c = MorrisDesign::Create(5, options);
  EXPECT_FALSE(a.grid_levels == c.grid_levels && a.step_parameter == c.step_parameter);
}

// f = sum c_i u_i: every elementary effect of u_i is c_i.
TEST(EstimateMorrisTest, LinearFunctionEffectsAreTheCoefficients) {
  const Eigen::Vector4d c(1.5, -2.0, 0.25, 0.0);
  const MorrisDesign d = MorrisDesign::Create(4, MorrisOptions{});
  const std::vector<MorrisEffect> m =
      EstimateMorris(d, Evaluate(d.Points(), [&](const Eigen::VectorXd& u) { return c.dot(u); }));
  ASSERT_EQ(m.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(m[i].effects, 10);
    EXPECT_NEAR(m[i].mu, c[i], 1e-12) << i;
    EXPECT_NEAR(m[i].mu_star, std::abs(c[i]), 1e-12) << i;
    EXPECT_NEAR(m[i].sigma, 0.0, 1e-12) << i;
  }
}

// f = 5 u1 + 2 u2 + u1 u3, u4 absent: EE1 = 5 + u3 in [5, 6], EE2 = 2,
// EE3 = u1 in [0, 1], EE4 = 0 exactly, so mu*1 > mu*2 > mu*3 > mu*4 = 0
// whatever the draws, and each mu* is known from the design.
TEST(EstimateMorrisTest, InteractionGivesSigmaAndTheExpectedOrder) {
  MorrisOptions options;
  options.trajectories = 20;
  const MorrisDesign d = MorrisDesign::Create(4, options);
  const Eigen::MatrixXd x = d.Points();
  const std::vector<MorrisEffect> m = EstimateMorris(
      d, Evaluate(x, [](const Eigen::VectorXd& u) { return 5 * u[0] + 2 * u[1] + u[0] * u[2]; }));
  // The expected effects of u1 and u3 from the coordinates at their steps.
  Eigen::VectorXd ee1(d.trajectories), ee3(d.trajectories);
  for (int t = 0; t < d.trajectories; ++t)
    for (int s = 0; s < d.k; ++s) {
      const int i = d.step_parameter[d.StepIndex(t, s)];
      if (i == 0) ee1[t] = 5 + x(d.PointRow(t, s), 2);
      if (i == 2) ee3[t] = x(d.PointRow(t, s), 0);
    }
  auto sample_sd = [](const Eigen::VectorXd& v) {
    return std::sqrt((v.array() - v.mean()).square().sum() / (v.size() - 1));
  };
  const double expected1 = ee1.mean(), expected3 = ee3.mean();
  std::printf("5 u1 + 2 u2 + u1 u3 (u4 absent), r = %d, p = %d:\n", d.trajectories, d.levels);
  for (int i = 0; i < 4; ++i)
    std::printf("  u%d  mu %.4f  mu* %.4f  sigma %.4f\n", i + 1, m[i].mu, m[i].mu_star, m[i].sigma);
  EXPECT_NEAR(m[0].mu_star, expected1, 1e-12);
  EXPECT_NEAR(m[1].mu_star, 2.0, 1e-12);
  EXPECT_NEAR(m[2].mu_star, expected3, 1e-12);
  EXPECT_EQ(m[3].mu_star, 0.0);
  EXPECT_EQ(m[3].sigma, 0.0);
  EXPECT_GT(m[0].mu_star, m[1].mu_star);
  EXPECT_GT(m[1].mu_star, m[2].mu_star);
  EXPECT_GT(m[2].mu_star, m[3].mu_star);
  EXPECT_NEAR(m[0].sigma, sample_sd(ee1), 1e-12);
  EXPECT_NEAR(m[2].sigma, sample_sd(ee3), 1e-12);
  EXPECT_GT(m[0].sigma, 0.1);  // u3 at u1's steps spans the grid
  EXPECT_GT(m[2].sigma, 0.1);
  EXPECT_NEAR(m[1].sigma, 0.0, 1e-12);
  // mu*3 / mu*1 is about 0.1 (0.5 / 5.5): it survives a 5 % threshold.
  EXPECT_EQ(MorrisSurvivors({m}, 0.05, 4), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(MorrisSurvivors({m}, 0.3, 4), (std::vector<int>{0, 1}));
}

// f = (u1 - 1/2)^2 + u2 on the 4-level grid (Delta = 2/3): u1's steps are
// 0 <-> 2/3 (EE = -1/3 going up) and 1/3 <-> 1 (EE = +1/3), so mu*_1 = 1/3
// exactly while mu_1 averages the signs out.
TEST(EstimateMorrisTest, SignChangingEffectMuStarIsTheMeanAbsoluteValue) {
  MorrisOptions options;
  options.trajectories = 40;
  const MorrisDesign d = MorrisDesign::Create(2, options);
  const std::vector<MorrisEffect> m = EstimateMorris(
      d, Evaluate(d.Points(), [](const Eigen::VectorXd& u) { return (u[0] - 0.5) * (u[0] - 0.5) + u[1]; }));
  std::printf("(u1 - 1/2)^2 + u2, r = %d: mu %.4f  mu* %.4f  sigma %.4f\n", d.trajectories, m[0].mu,
              m[0].mu_star, m[0].sigma);
  EXPECT_NEAR(m[0].mu_star, 1.0 / 3, 1e-12);
  EXPECT_LT(std::abs(m[0].mu), m[0].mu_star - 0.05);
  EXPECT_GT(m[0].sigma, 0.2);
  EXPECT_NEAR(m[1].mu_star, 1.0, 1e-12);
}

// Ishigami with a fourth coordinate that does not enter.
TEST(EstimateMorrisTest, IshigamiDummyParameterScreenedOut) {
  MorrisOptions options;
  options.trajectories = 50;
  const MorrisDesign d = MorrisDesign::Create(4, options);
  const std::vector<MorrisEffect> m = EstimateMorris(d, Evaluate(d.Points(), [](const Eigen::VectorXd& u) {
    const double x1 = -pi + 2 * pi * u[0], x2 = -pi + 2 * pi * u[1], x3 = -pi + 2 * pi * u[2];
    return std::sin(x1) + 7 * std::sin(x2) * std::sin(x2) + 0.1 * std::pow(x3, 4) * std::sin(x1);
  }));
  std::printf("Ishigami + dummy u4, r = %d, p = %d:\n", d.trajectories, d.levels);
  for (int i = 0; i < 4; ++i)
    std::printf("  u%d  mu %.4f  mu* %.4f  sigma %.4f\n", i + 1, m[i].mu, m[i].mu_star, m[i].sigma);
  EXPECT_EQ(m[3].mu_star, 0.0);
  EXPECT_EQ(m[3].sigma, 0.0);
  // x3 enters only through its interaction with x1: mu* > 0 and sigma > 0.
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(m[i].mu_star, 0.5) << i;
    EXPECT_GT(m[i].sigma, 0.5) << i;
  }
  EXPECT_EQ(MorrisSurvivors({m}, 0.1, 4), (std::vector<int>{0, 1, 2}));
}

TEST(EstimateMorrisTest, FailedPointDropsTheEffectsThatTouchIt) {
  const Eigen::Vector3d c(1.0, 2.0, 3.0);
  MorrisOptions options;
  options.trajectories = 4;
  const MorrisDesign d = MorrisDesign::Create(3, options);
  Eigen::VectorXd f = Evaluate(d.Points(), [&](const Eigen::VectorXd& u) { return c.dot(u); });
  f[d.PointRow(1, 1)] = kNaN;  // between trajectory 1's steps 0 and 1
  f[d.PointRow(2, 0)] = kNaN;  // before trajectory 2's step 0 only
  std::vector<int> expected(3, options.trajectories);
  --expected[d.step_parameter[d.StepIndex(1, 0)]];
  --expected[d.step_parameter[d.StepIndex(1, 1)]];
  --expected[d.step_parameter[d.StepIndex(2, 0)]];
  const std::vector<MorrisEffect> m = EstimateMorris(d, f);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(m[i].effects, expected[i]) << i;
    EXPECT_NEAR(m[i].mu_star, c[i], 1e-12) << i;
  }
  EXPECT_THROW(EstimateMorris(d, f.head(5)), std::invalid_argument);
  // All failed: nothing defined.
  const std::vector<MorrisEffect> none = EstimateMorris(d, Eigen::VectorXd::Constant(f.size(), kNaN));
  EXPECT_EQ(none[0].effects, 0);
  EXPECT_TRUE(std::isnan(none[0].mu) && std::isnan(none[0].mu_star) && std::isnan(none[0].sigma));
}

TEST(MorrisSurvivorsTest, ThresholdPerOutputCapByRatioAscendingOrder) {
  // Output 0: parameter 0 dominates; output 1 (another scale): 3 and 4.
  const std::vector<MorrisEffect> out0 = {Effect(10.0), Effect(0.5), Effect(2.0), Effect(0.0), Effect(0.9)};
  const std::vector<MorrisEffect> out1 = {Effect(0.0), Effect(0.001), Effect(0.002), Effect(0.03), Effect(0.02)};
  // Ratios: 0: 1, 1: 0.05, 2: 0.2 (output 0), 3: 1, 4: 0.667 (output 1).
  EXPECT_EQ(MorrisSurvivors({out0}, 0.1, 5), (std::vector<int>{0, 2}));
  EXPECT_EQ(MorrisSurvivors({out1}, 0.1, 5), (std::vector<int>{3, 4}));  // 2: 0.067
  EXPECT_EQ(MorrisSurvivors({out0, out1}, 0.1, 5), (std::vector<int>{0, 2, 3, 4}));
  EXPECT_EQ(MorrisSurvivors({out0, out1}, 0.1, 3), (std::vector<int>{0, 3, 4}));
  EXPECT_EQ(MorrisSurvivors({out0, out1}, 0.1, 1), (std::vector<int>{0}));  // tie 0, 3: lower index
  EXPECT_EQ(MorrisSurvivors({out0, out1}, 1.0, 5), (std::vector<int>{0, 3}));
  EXPECT_EQ(MorrisSurvivors({out0}, 0.04, 5), (std::vector<int>{0, 1, 2, 4}));  // 3 (mu* = 0) never
  // An output that did not move keeps nobody; NaN mu* is no evidence.
  const std::vector<MorrisEffect> flat(5, Effect(0.0));
  EXPECT_TRUE(MorrisSurvivors({flat}, 0.1, 5).empty());
  std::vector<MorrisEffect> with_nan = out0;
  with_nan[1] = Effect(kNaN);
  EXPECT_EQ(MorrisSurvivors({with_nan}, 0.01, 5), (std::vector<int>{0, 2, 4}));
  EXPECT_TRUE(MorrisSurvivors({}, 0.1, 5).empty());
  EXPECT_EQ(MorrisSurvivors({out0, out1}, 0.0, 5), (std::vector<int>{0, 1, 2, 3, 4}));  // all that move
  EXPECT_EQ(MorrisSurvivors({out0}, 0.0, 5), (std::vector<int>{0, 1, 2, 4}));
  EXPECT_THROW(MorrisSurvivors({out0}, -0.1, 5), std::invalid_argument);
  EXPECT_THROW(MorrisSurvivors({out0}, kNaN, 5), std::invalid_argument);
  EXPECT_THROW(MorrisSurvivors({out0}, 1.5, 5), std::invalid_argument);
  EXPECT_THROW(MorrisSurvivors({out0}, 0.1, 0), std::invalid_argument);
  EXPECT_THROW(MorrisSurvivors({out0, {Effect(1.0)}}, 0.1, 5), std::invalid_argument);
}

}  // namespace
}  // namespace rowflow::sensitivity
