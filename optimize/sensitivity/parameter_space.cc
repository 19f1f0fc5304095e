#include "optimize/sensitivity/parameter_space.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace rowflow::sensitivity {

const char* DistributionName(Distribution d) { return d == Distribution::kUniform ? "uniform" : "normal"; }

double NormalCdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

double NormalQuantile(double p) {
  if (p <= 0.0) return -std::numeric_limits<double>::infinity();
  if (p >= 1.0) return std::numeric_limits<double>::infinity();
  // Acklam's coefficients.
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02, -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00, 2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  const double lo = 0.02425;
  double x;
  if (p < lo) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - lo) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  // One Halley step on Phi(x) - p.
  const double e = NormalCdf(x) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

namespace {
double Pdf(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2 * M_PI); }
}  // namespace

std::pair<double, double> SensitivityParameter::TruncationQuantiles() const {
  return {NormalCdf((lower - mean) / std), NormalCdf((upper - mean) / std)};
}

double SensitivityParameter::EffectWidth() const {
  return distribution == Distribution::kUniform ? upper - lower : 2.0 * std;
}

double SensitivityParameter::FromUnit(double u) const {
  if (distribution == Distribution::kUniform) return lower + u * (upper - lower);
  const auto [pa, pb] = TruncationQuantiles();
  const double x = mean + std * NormalQuantile(pa + u * (pb - pa));
  return std::min(upper, std::max(lower, x));
}

double SensitivityParameter::DerivativeFromUnit(double u) const {
  if (distribution == Distribution::kUniform) return upper - lower;
  const auto [pa, pb] = TruncationQuantiles();
  const double z = NormalQuantile(pa + u * (pb - pa));
  return std * (pb - pa) / Pdf(z);
}

double SensitivityParameter::ToUnit(double x) const {
  if (distribution == Distribution::kUniform) return (x - lower) / (upper - lower);
  const auto [pa, pb] = TruncationQuantiles();
  return (NormalCdf((x - mean) / std) - pa) / (pb - pa);
}

bool SensitivityParameter::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = fmt::format("parameter {}: {}", name, m);
    return false;
  };
  if (!(std::isfinite(lower) && std::isfinite(upper) && lower < upper))
    return fail(fmt::format("range [{}, {}] {}: lower must be below upper, both finite", lower, upper, unit));
  if (distribution == Distribution::kNormal) {
    if (!(std > 0.0 && std::isfinite(std))) return fail(fmt::format("std = {} {}: allowed > 0", std, unit));
    if (!(mean >= lower && mean <= upper))
      return fail(fmt::format("mean = {} {}: allowed within [{}, {}]", mean, unit, lower, upper));
  }
  if (!(nominal >= lower && nominal <= upper))
    return fail(fmt::format("nominal value {} {} (the case's): outside the range [{}, {}]", nominal, unit, lower,
                            upper));
  return true;
}

Eigen::MatrixXd FromUnit(const std::vector<SensitivityParameter>& parameters, const Eigen::MatrixXd& u) {
  Eigen::MatrixXd x(u.rows(), u.cols());
  for (Eigen::Index i = 0; i < u.rows(); ++i)
    for (Eigen::Index j = 0; j < u.cols(); ++j) x(i, j) = parameters[j].FromUnit(u(i, j));
  return x;
}

}  // namespace rowflow::sensitivity
