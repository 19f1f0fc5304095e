// DGSM: a linear function's nu_i = c_i^2 exactly and its bound 12/pi^2
// S_Ti; the Ishigami function's nu_i against their closed forms and its
// bounds above the exact total indices; failed rows dropped and counted;
// a constant output; the sampler's determinism.
#include "optimize/sensitivity/dgsm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>

namespace rowflow::sensitivity {
namespace {

using std::numbers::pi;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

bool BitEqual(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(DgsmTest, LinearFunctionNuIsTheSquaredCoefficient) {
  const Eigen::Vector4d c(1.0, -2.0, 3.0, 0.0);
  const int n = 2000;
  const Eigen::MatrixXd u = UniformSamples(n, 4, 1);
  const Eigen::VectorXd f = u * c;
  const Eigen::MatrixXd gradients = Eigen::VectorXd::Ones(n) * c.transpose();
  const DgsmResult r = EstimateDgsm(gradients, f);
  EXPECT_EQ(r.samples, n);
  EXPECT_EQ(r.failed, 0);
  ASSERT_EQ(r.nu.size(), 4u);
  std::printf("Linear (1, -2, 3, 0), n = %d: V %.4f (exact %.4f)\n", n, r.variance, c.squaredNorm() / 12);
  for (int i = 0; i < 4; ++i) {
    const double exact_total = c[i] * c[i] / c.squaredNorm();
    std::printf("  u%d  nu %.6f  bound %.4f  (12/pi^2 S_T = %.4f, S_T = %.4f)\n", i + 1, r.nu[i],
                r.total_upper_bound[i], 12 / (pi * pi) * exact_total, exact_total);
    EXPECT_NEAR(r.nu[i], c[i] * c[i], 1e-12 * c[i] * c[i]) << i;
    // V = sum c^2 / 12 to sampling error (about 3 % here), so the bound
    // is 12/pi^2 S_T = 1.22 S_T to the same relative error.
    EXPECT_NEAR(r.total_upper_bound[i], 12 / (pi * pi) * exact_total, 0.1 * exact_total + 1e-15) << i;
    EXPECT_GE(r.total_upper_bound[i], exact_total) << i;
  }
  EXPECT_EQ(r.nu[3], 0.0);
  EXPECT_NEAR(r.variance, c.squaredNorm() / 12, 0.03 * c.squaredNorm() / 12);
}

// Ishigami (a = 7, b = 0.1, x = -pi + 2 pi u, df/du = 2 pi df/dx):
// nu_1 = 4 pi^2 E[cos^2 x1] E[(1 + b x3^4)^2] = 2 pi^2 (1 + 2 b pi^4/5 +
// b^2 pi^8/9), nu_2 = 4 pi^2 E[a^2 sin^2 2x2] = 2 pi^2 a^2, nu_3 = 4 pi^2
// E[16 b^2 x3^6 sin^2 x1] = 32 pi^2 b^2 pi^6 / 7.
TEST(DgsmTest, IshigamiNuMatchesClosedFormAndBoundsTheTotalIndices) {
  const double a = 7.0, b = 0.1, pi4 = std::pow(pi, 4), pi6 = std::pow(pi, 6), pi8 = std::pow(pi, 8);
  const double exact_nu[3] = {2 * pi * pi * (1 + 2 * b * pi4 / 5 + b * b * pi8 / 9), 2 * pi * pi * a * a,
                              32 * pi * pi * b * b * pi6 / 7};
  const double V = a * a / 8 + b * pi4 / 5 + b * b * pi8 / 18 + 0.5;
  const double V1 = 0.5 * (1 + b * pi4 / 5) * (1 + b * pi4 / 5), V13 = b * b * pi8 * (1.0 / 18 - 1.0 / 50);
  const double exact_total[3] = {(V1 + V13) / V, a * a / 8 / V, V13 / V};

  const int n = 20000;
  const Eigen::MatrixXd u = UniformSamples(n, 3, 1);
  Eigen::MatrixXd gradients(n, 3);
  Eigen::VectorXd f(n);
  for (int s = 0; s < n; ++s) {
    const double x1 = -pi + 2 * pi * u(s, 0), x2 = -pi + 2 * pi * u(s, 1), x3 = -pi + 2 * pi * u(s, 2);
    f[s] = std::sin(x1) + a * std::sin(x2) * std::sin(x2) + b * std::pow(x3, 4) * std::sin(x1);
    gradients(s, 0) = 2 * pi * std::cos(x1) * (1 + b * std::pow(x3, 4));
    gradients(s, 1) = 2 * pi * a * std::sin(2 * x2);
    gradients(s, 2) = 2 * pi * 4 * b * std::pow(x3, 3) * std::sin(x1);
  }
  const DgsmResult r = EstimateDgsm(gradients, f);
  std::printf("Ishigami, n = %d, seed 1: V %.4f (exact %.4f)\n", n, r.variance, V);
  for (int i = 0; i < 3; ++i) {
    // Standard error of the mean of g^2 from the same samples.
    const Eigen::ArrayXd g2 = gradients.col(i).array().square();
    const double se = std::sqrt((g2 - g2.mean()).square().sum() / (n - 1) / n);
    std::printf("  x%d  nu %.3f +- %.3f (exact %.3f)  bound %.4f >= S_T %.4f\n", i + 1, r.nu[i], se,
                exact_nu[i], r.total_upper_bound[i], exact_total[i]);
    EXPECT_NEAR(r.nu[i], exact_nu[i], 4 * se) << i;
    EXPECT_GE(r.total_upper_bound[i], exact_total[i]) << i;
    EXPECT_NEAR(r.total_upper_bound[i], exact_nu[i] / (pi * pi * V), 0.05 * exact_nu[i] / (pi * pi * V)) << i;
  }
}

TEST(DgsmTest, FailedRowsDroppedAndCounted) {
  const int n = 50;
  const Eigen::MatrixXd u = UniformSamples(n, 2, 7);
  Eigen::MatrixXd gradients(n, 2);
  Eigen::VectorXd f(n);
  for (int s = 0; s < n; ++s) {
    f[s] = u(s, 0) * u(s, 0) + u(s, 1);
    gradients.row(s) << 2 * u(s, 0), 1.0;
  }
  Eigen::MatrixXd g_failed = gradients;
  Eigen::VectorXd f_failed = f;
  g_failed(4, 1) = kNaN;
  f_failed[9] = kNaN;
  g_failed(30, 0) = std::numeric_limits<double>::infinity();
  const DgsmResult r = EstimateDgsm(g_failed, f_failed);
  EXPECT_EQ(r.samples, n);
  EXPECT_EQ(r.failed, 3);
  // The same as without rows 4, 9, 30.
  Eigen::MatrixXd g_kept(n - 3, 2);
  Eigen::VectorXd f_kept(n - 3);
  for (int s = 0, row = 0; s < n; ++s) {
    if (s == 4 || s == 9 || s == 30) continue;
    g_kept.row(row) = gradients.row(s);
    f_kept[row++] = f[s];
  }
  const DgsmResult e = EstimateDgsm(g_kept, f_kept);
  EXPECT_TRUE(BitEqual(r.variance, e.variance));
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(BitEqual(r.nu[i], e.nu[i])) << i;
    EXPECT_TRUE(BitEqual(r.total_upper_bound[i], e.total_upper_bound[i])) << i;
    EXPECT_TRUE(std::isfinite(r.nu[i]));
  }
  EXPECT_THROW(EstimateDgsm(gradients, f.head(n - 1)), std::invalid_argument);
}

TEST(DgsmTest, ConstantOutputHasNoBound) {
  const DgsmResult r = EstimateDgsm(Eigen::MatrixXd::Zero(10, 2), Eigen::VectorXd::Constant(10, 4.0));
  EXPECT_EQ(r.variance, 0.0);
  EXPECT_EQ(r.nu[0], 0.0);
  EXPECT_TRUE(std::isnan(r.total_upper_bound[0]) && std::isnan(r.total_upper_bound[1]));
  const DgsmResult none = EstimateDgsm(Eigen::MatrixXd::Constant(3, 2, kNaN), Eigen::VectorXd::Zero(3));
  EXPECT_EQ(none.failed, 3);
  EXPECT_TRUE(std::isnan(none.nu[0]) && std::isnan(none.variance));
}

TEST(UniformSamplesTest, DeterministicInTheUnitCube) {
  const Eigen::MatrixXd a = UniformSamples(100, 3, 5), b = UniformSamples(100, 3, 5);
  ASSERT_EQ(a.rows(), 100);
  ASSERT_EQ(a.cols(), 3);
  EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(double) * a.size()), 0);
  EXPECT_GE(a.minCoeff(), 0.0);
  EXPECT_LT(a.maxCoeff(), 1.0);
  EXPECT_NEAR(a.mean(), 0.5, 0.1);
  const Eigen::MatrixXd c = UniformSamples(100, 3, 6);
  EXPECT_EQ((a.array() == c.array()).count(), 0);
  EXPECT_THROW(UniformSamples(-1, 3, 1), std::invalid_argument);
}

}  // namespace
}  // namespace rowflow::sensitivity
