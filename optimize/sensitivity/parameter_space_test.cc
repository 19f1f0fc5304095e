#include "optimize/sensitivity/parameter_space.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rowflow::sensitivity {
namespace {

TEST(ParameterSpace, NormalQuantileInvertsTheCdf) {
  double worst = 0.0;
  for (double p = 1e-12; p < 1.0; p = p < 0.5 ? p * 3.0 : 1.0 - (1.0 - p) / 3.0) {
    worst = std::max(worst, std::abs(NormalCdf(NormalQuantile(p)) - p) / std::min(p, 1.0 - p));
    if (1.0 - p < 1e-12) break;
  }
  std::printf("normal quantile: worst relative error of Phi(Phi^-1(p)) - p: %.2e\n", worst);
  EXPECT_LT(worst, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-14);
  EXPECT_EQ(NormalQuantile(0.5), 0.0);
}

TEST(ParameterSpace, UniformAndTruncatedNormalMaps) {
  SensitivityParameter u{"a", "m", Distribution::kUniform, 1.0, 3.0, 0, 0, 2.0, "study"};
  EXPECT_DOUBLE_EQ(u.FromUnit(0.25), 1.5);
  EXPECT_DOUBLE_EQ(u.DerivativeFromUnit(0.7), 2.0);
  EXPECT_DOUBLE_EQ(u.ToUnit(1.5), 0.25);
  EXPECT_DOUBLE_EQ(u.EffectWidth(), 2.0);
  SensitivityParameter n{"b", "1", Distribution::kNormal, 0.6, 1.4, 1.0, 0.1, 1.0, "study"};
  EXPECT_NEAR(n.FromUnit(0.5), 1.0, 1e-15);
  EXPECT_NEAR(n.FromUnit(0.0), 0.6, 1e-12);
  EXPECT_NEAR(n.FromUnit(1.0), 1.4, 1e-12);
  EXPECT_DOUBLE_EQ(n.EffectWidth(), 0.2);
  for (double q : {0.01, 0.2, 0.5, 0.9}) {
    EXPECT_NEAR(n.ToUnit(n.FromUnit(q)), q, 1e-12);
    const double h = 1e-6;
    const double fd = (n.FromUnit(q + h) - n.FromUnit(q - h)) / (2 * h);
    EXPECT_NEAR(n.DerivativeFromUnit(q), fd, 1e-6 * std::abs(fd)) << q;
  }
}

TEST(ParameterSpace, RefusesBadRangesByName) {
  std::string error;
  SensitivityParameter p{"crew.rower_2.phase_offset", "1", Distribution::kUniform, 0.1, -0.1, 0, 0, 0, "study"};
  EXPECT_FALSE(p.IsValid(&error));
  EXPECT_NE(error.find("crew.rower_2.phase_offset"), std::string::npos) << error;
  p.lower = -0.1, p.upper = 0.1, p.nominal = 0.2;
  EXPECT_FALSE(p.IsValid(&error));
  EXPECT_NE(error.find("nominal"), std::string::npos) << error;
  p.nominal = 0.0;
  EXPECT_TRUE(p.IsValid(&error)) << error;
  p.distribution = Distribution::kNormal, p.mean = 0.0, p.std = 0.0;
  EXPECT_FALSE(p.IsValid(&error));
  EXPECT_NE(error.find("std = 0"), std::string::npos) << error;
}

}  // namespace
}  // namespace rowflow::sensitivity
