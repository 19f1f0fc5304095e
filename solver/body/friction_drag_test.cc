#include "solver/body/friction_drag.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace rowflow {
namespace {

TEST(FrictionDrag, IttcLineAboveTheBlend) {
  const FrictionDragOptions o;
  const double re = 5e7;  // a quad at 4 m/s
  EXPECT_NEAR(FrictionCoefficient(o, re, nullptr),
              0.075 / std::pow(std::log10(re) - 2.0, 2), 1e-15);
}

TEST(FrictionDrag, BlasiusBelowTheBlend) {
  const FrictionDragOptions o;
  EXPECT_NEAR(FrictionCoefficient(o, 1e3, nullptr), 1.328 / std::sqrt(1e3), 1e-15);
}

// C_f and dC_f/dRe are continuous across both ends of the blend, and the
// analytic derivative matches central differences everywhere.
TEST(FrictionDrag, BlendIsSmooth) {
  const FrictionDragOptions o;
  for (double lg = 2.5; lg <= 7.0; lg += 0.0625) {
    const double re = std::pow(10.0, lg), h = 1e-6 * re;
    double d = 0;
    FrictionCoefficient(o, re, &d);
    const double fd =
        (FrictionCoefficient(o, re + h, nullptr) - FrictionCoefficient(o, re - h, nullptr)) /
        (2 * h);
    EXPECT_NEAR(d, fd, 1e-6 * std::abs(fd) + 1e-16) << "log10 Re = " << lg;
  }
  for (double edge : {o.ittc_b + o.blend_start_decades, o.ittc_b + o.blend_end_decades}) {
    const double re = std::pow(10.0, edge);
    double dl = 0, dr = 0;
    const double cl = FrictionCoefficient(o, re * (1 - 1e-9), &dl);
    const double cr = FrictionCoefficient(o, re * (1 + 1e-9), &dr);
    EXPECT_NEAR(cl, cr, 1e-10);
    EXPECT_NEAR(dl, dr, 1e-6 * std::abs(dl));
  }
}

TEST(FrictionDrag, DragOpposesMotionAndDerivativeMatches) {
  const FrictionDragOptions o;
  for (double u : {-3.0, 0.01, 0.5, 6.0}) {
    const FrictionDrag d = ComputeFrictionDrag(o, 1000, 12.8, 4.6, u);
    EXPECT_GT(d.drag_N * u, 0.0);
    const double h = 1e-6;
    const double fd = (ComputeFrictionDrag(o, 1000, 12.8, 4.6, u + h).drag_N -
                       ComputeFrictionDrag(o, 1000, 12.8, 4.6, u - h).drag_N) /
                      (2 * h);
    EXPECT_NEAR(d.d_drag_d_speed_N_s_m, fd, 1e-5 * std::abs(fd));
  }
  EXPECT_EQ(ComputeFrictionDrag(o, 1000, 12.8, 4.6, 0.0).drag_N, 0.0);
}

TEST(FrictionDrag, FormFactorAndAEnterAsAProduct) {
  FrictionDragOptions a, b;
  a.form_factor_k = 0.1;
  b.form_factor_k = 0.0;
  b.ittc_a = a.ittc_a * 1.1;
  EXPECT_NEAR(ComputeFrictionDrag(a, 1000, 12, 4, 5).drag_N,
              ComputeFrictionDrag(b, 1000, 12, 4, 5).drag_N, 1e-10);
}

TEST(FrictionDrag, RejectsBlendReachingTheSingularity) {
  FrictionDragOptions o;
  o.blend_start_decades = 0.0;
  std::string e;
  EXPECT_FALSE(o.IsValid(&e));
  EXPECT_NE(e.find("blend_start_decades"), std::string::npos);
}

TEST(FrictionDrag, DerivativesAreExactAndShowWhatIsIdentifiable) {
  FrictionDragOptions o;
  const double rho = 1000, length = 12.5, area = 6.0;
  for (double u : {-4.0, 1e-4, 0.02, 5.9}) {  // turbulent, laminar, blend, racing
    const FrictionDragDerivatives g = DifferentiateFrictionDrag(o, rho, length, area, u);
    EXPECT_DOUBLE_EQ(g.drag_N, ComputeFrictionDrag(o, rho, length, area, u).drag_N);
    auto drag = [&](double du, double da, double dl, double dA, double dB, double dK) {
      FrictionDragOptions p = o;
      p.ittc_a += dA;
      p.ittc_b += dB;
      p.form_factor_k += dK;
      return ComputeFrictionDrag(p, rho, length + dl, area + da, u + du).drag_N;
    };
    auto central = [&](int which) {
      double h[6] = {0, 0, 0, 0, 0, 0};
      const double scale[6] = {1e-6 * std::max(std::abs(u), 1e-3), 1e-6, 1e-6, 1e-7, 1e-6, 1e-6};
      h[which] = scale[which];
      const double plus = drag(h[0], h[1], h[2], h[3], h[4], h[5]);
      const double minus = drag(-h[0], -h[1], -h[2], -h[3], -h[4], -h[5]);
      return (plus - minus) / (2 * scale[which]);
    };
    const double exact[6] = {g.d_speed_N_s_m, g.d_area_N_m2, g.d_length_N_m,
                             g.d_ittc_a_N,    g.d_ittc_b_N,  g.d_form_factor_k_N};
    for (int w = 0; w < 6; ++w)
      EXPECT_NEAR(exact[w], central(w), 1e-6 * (std::abs(exact[w]) + std::abs(g.drag_N) + 1e-9))
          << "u " << u << " derivative " << w;
  }
  // Turbulent range: D is proportional to (1 + k) a, so a dD/da = (1 + k)
  // dD/dk = D and only the product can be calibrated.
  const FrictionDragDerivatives t = DifferentiateFrictionDrag(o, rho, length, area, 5.9);
  EXPECT_NEAR(o.ittc_a * t.d_ittc_a_N, t.drag_N, 1e-12 * std::abs(t.drag_N));
  EXPECT_NEAR((1 + o.form_factor_k) * t.d_form_factor_k_N, t.drag_N, 1e-12 * std::abs(t.drag_N));
  // In the laminar range a and b do not matter.
  const FrictionDragDerivatives l = DifferentiateFrictionDrag(o, rho, length, area, 1e-4);
  EXPECT_EQ(l.d_ittc_a_N, 0.0);
  EXPECT_EQ(l.d_ittc_b_N, 0.0);
}

}  // namespace
}  // namespace rowflow
