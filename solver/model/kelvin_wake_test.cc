#include "solver/model/kelvin_wake.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "solver/mesh/rectangle_mesh.h"

namespace rowflow {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

// Boat-fixed domain of the synthetic wakes: x in [-12, 2] m, y in [-6, 6] m,
// near-equilateral triangles of 0.05 m (about 155 000 cells). The bow is at
// x = 0 on the track y = 0, so d = -x.
RectangleMeshOptions DomainOptions() {
  RectangleMeshOptions o;
  o.x_min_m = -12.0;
  o.x_max_m = 2.0;
  o.y_min_m = -6.0;
  o.y_max_m = 6.0;
  o.spacing_m = 0.05;
  return o;
}

struct Domain {
  Mesh mesh = MakeRectangleMesh(DomainOptions());
  PointLocator locator{mesh};
  CellFieldSampler sampler{mesh, locator};
};

const Domain& TestDomain() {
  static const Domain domain;
  return domain;
}

// 0 below s = 0, 1 above s = 1, C1 in between.
double SmoothStep(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * (3 - 2 * s);
}

// Steady Kelvin-like wake behind the bow, d = -x (m), as a function of d and
// |y| (m), with k = 2 pi / wavelength and the cusp line L(d) = tan(alpha) d + y0:
//   eta = amplitude * onset(d) * [
//       (cos(k d + phase) - set_down) exp(-y^2 / (2 s^2))                 transverse waves
//     + c(d) exp(-(|y| - L)^2 / (2 sigma^2)) cos(k2 d + phase)             cusp
//     + diverging c(d) exp(-(|y| - L / 2)^2 / (2 sigma^2)) cos(k d + phase) diverging waves
//     + ripple step(|y| - L - 0.8 m) (1 + cos(2 pi (|y| - 0.2 m) / 0.4 m)) / 2 ].
// The transverse waves ride on the steady depression the hull leaves on the
// track (which the mean on the track removes). k2 = sqrt(3/2) k is Kelvin's:
// the waves at the cusp have wavenumber 3/2 k and travel at 35.26 deg to the
// track. c(d) = 2 (2 m / d)^(1/3) (the cusp amplitude decays as d^(-1/3))
// keeps the cusp the largest envelope maximum at every distance. Two decoys
// test the choice of the maximum: the weaker diverging-wave ridge half-way to
// the cusp line (an inner maximum above the threshold), and the ripple
// (numerical noise outside the wedge) whose envelope maxima reach
// |y| = 5.8 m, below the threshold.
struct SyntheticWake {
  double alpha_deg = 19.47;    // cusp-line half-angle
  double wavelength_m = 2.0;   // transverse wavelength
  double phase_rad = 1.0;      // of both wave systems at the bow (arbitrary)
  double amplitude_m = 0.02;   // of the transverse waves
  double track_width_m = 0.5;  // s
  double cusp_width_m = 0.25;  // sigma
  double apex_offset_m = 0.5;  // y0: the cusp line at the bow
  double set_down = 0.4;       // depression on the track / amplitude_m
  double diverging = 0.5;      // diverging-wave ridge amplitude / cusp amplitude
  double ripple = 0.1;         // ripple amplitude / amplitude_m

  double k() const { return 2 * M_PI / wavelength_m; }
  double CuspLine(double d) const { return std::tan(alpha_deg * kDegToRad) * d + apex_offset_m; }

  double Eta(double d, double y) const {
    y = std::abs(y);
    const double c = 2.0 * std::cbrt(2.0 / std::max(d, 0.5));
    const double transverse = (std::cos(k() * d + phase_rad) - set_down) *
                              std::exp(-y * y / (2 * track_width_m * track_width_m));
    const double cusp =
        c * std::exp(-std::pow(y - CuspLine(d), 2) / (2 * cusp_width_m * cusp_width_m)) *
        std::cos(std::sqrt(1.5) * k() * d + phase_rad);
    const double inner =
        diverging * c *
        std::exp(-std::pow(y - 0.5 * CuspLine(d), 2) / (2 * cusp_width_m * cusp_width_m)) *
        std::cos(k() * d + phase_rad);
    const double outside = ripple * SmoothStep((y - CuspLine(d) - 0.8) / 0.5) *
                           (0.5 + 0.5 * std::cos(2 * M_PI * (y - 0.2) / 0.4));
    return amplitude_m * SmoothStep(d) * (transverse + cusp + inner + outside);
  }
};

Eigen::VectorXd CellField(const std::function<double(double d, double y)>& eta) {
  const Mesh& mesh = TestDomain().mesh;
  Eigen::VectorXd e(mesh.num_cells());
  for (int i = 0; i < mesh.num_cells(); ++i) {
    const Eigen::Vector2d& c = mesh.cell_centroid(i);
    e[i] = eta(-c.x(), c.y());
  }
  return e;
}

KelvinWakeResult Measure(const Eigen::VectorXd& eta, const KelvinWakeOptions& options,
                         double x_ref_m = 0.0) {
  const Domain& domain = TestDomain();
  return MeasureKelvinWake(domain.mesh, domain.sampler, eta, x_ref_m, 0.0, options);
}

// Sections 0.1 m apart. With the default 1 m the sections sample the phase of
// the cusp waves in the envelope window (period pi / k2 = 0.8 m for a 2 m
// transverse wavelength) at few, aliased values: each cusp point can sit
// anywhere on the ridge within the window (up to tan(alpha) * window / 2 =
// 0.18 m off the cusp line at 19.47 deg), and with nine sections that
// scatter alone moves the fitted angle by up to about 1 deg depending on the
// phase. 81 sections average it below 0.2 deg for every phase.
KelvinWakeOptions FineSections() {
  KelvinWakeOptions o;
  o.sections = 81;
  return o;
}

// The measurement reproduces the least-squares line through its own points.
void ExpectFitOfPoints(const KelvinWakeResult& r) {
  double sd = 0, sy = 0, sdd = 0, sdy = 0;
  for (const auto& p : r.cusp_points_m) {
    sd += p[0];
    sy += p[1];
    sdd += p[0] * p[0];
    sdy += p[0] * p[1];
  }
  const double n = r.cusp_points_m.size();
  const double b = (n * sdy - sd * sy) / (n * sdd - sd * sd);
  const double a = (sy - b * sd) / n;
  double ss = 0;
  for (const auto& p : r.cusp_points_m) ss += std::pow(p[1] - a - b * p[0], 2);
  EXPECT_NEAR(r.half_angle_deg, std::atan(b) / kDegToRad, 1e-9);
  EXPECT_NEAR(r.fit_rms_m, std::sqrt(ss / n), 1e-9);
}

void ExpectMeasures(const SyntheticWake& wake) {
  const KelvinWakeOptions o = FineSections();
  const Eigen::VectorXd eta = CellField([&](double d, double y) { return wake.Eta(d, y); });
  const KelvinWakeResult r = Measure(eta, o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(r.half_angle_deg, wake.alpha_deg, 0.5);
  EXPECT_NEAR(r.transverse_wavelength_m, wake.wavelength_m, 0.02 * wake.wavelength_m);
  // Both sides of every section, each on the cusp ridge: within the ridge's
  // lateral travel across half the envelope window (plus 0.05 m) of the cusp
  // line, far from the transverse crest (|y| < 0.5 m) and the ripple (more
  // than 0.8 m outside).
  EXPECT_EQ(r.cusp_points, 2 * o.sections);
  ASSERT_EQ(r.cusp_points_m.size(), static_cast<size_t>(r.cusp_points));
  const double tolerance_m =
      std::tan(wake.alpha_deg * kDegToRad) * 0.5 * o.envelope_window_m + 0.05;
  for (const auto& p : r.cusp_points_m)
    EXPECT_NEAR(p[1], wake.CuspLine(p[0]), tolerance_m) << "cusp point at d = " << p[0] << " m";
  ExpectFitOfPoints(r);
  // One crossing per half wavelength over d in [2, 10] m (give or take one
  // at the ends).
  EXPECT_NEAR(r.crossings, 2 * (o.d_max_m - o.d_min_m) / wake.wavelength_m, 1.0);
  fmt::print(
      "alpha {} deg, wavelength {} m: measured {:.3f} deg, {:.4f} m (fit rms {:.3f} m, "
      "{} points, {} crossings)\n",
      wake.alpha_deg, wake.wavelength_m, r.half_angle_deg, r.transverse_wavelength_m, r.fit_rms_m,
      r.cusp_points, r.crossings);

  // The ripple outside the wedge is a live trap: with a threshold below its
  // level its maxima (out to |y| = 5.8 m at every distance) are taken for the
  // cusp and the angle is wrong.
  KelvinWakeOptions low = o;
  low.threshold = 0.05;
  const KelvinWakeResult trapped = Measure(eta, low);
  EXPECT_FALSE(trapped.ok && std::abs(trapped.half_angle_deg - wake.alpha_deg) < 5.0)
      << trapped.half_angle_deg << " deg, " << trapped.message;
}

TEST(KelvinWake, MeasuresTheKelvinHalfAngleAndTransverseWavelength) {
  ExpectMeasures(SyntheticWake{});
}

TEST(KelvinWake, FollowsAWiderWedgeAndShorterWaves) {
  SyntheticWake wake;
  wake.alpha_deg = 25.0;
  wake.wavelength_m = 1.5;
  wake.phase_rad = 2.5;
  ExpectMeasures(wake);
}

// Steady ridges without waves along the cusp line and, `diverging` times
// weaker, half-way to it (m).
double SteadyRidges(const SyntheticWake& wake, double diverging, double d, double y) {
  const double y2 = 2 * wake.cusp_width_m * wake.cusp_width_m;
  y = std::abs(y);
  return wake.amplitude_m * SmoothStep(d) *
         (std::exp(-std::pow(y - wake.CuspLine(d), 2) / y2) +
          diverging * std::exp(-std::pow(y - 0.5 * wake.CuspLine(d), 2) / y2));
}

// A zero window: the envelope is the ridge's profile itself.
KelvinWakeOptions ProfileOnly() {
  KelvinWakeOptions o;
  o.envelope_window_m = 0.0;
  return o;
}

TEST(KelvinWake, LocatesTheCuspToSubSampleAccuracy) {
  // Samples every 0.1 m (0.4 sigma): the parabola puts each cusp point on
  // the crest of the ridge to a few millimetres (a sample grid alone would
  // leave up to 0.05 m).
  const SyntheticWake wake;
  KelvinWakeOptions o = ProfileOnly();
  o.sample_spacing_m = 0.1;
  const KelvinWakeResult r =
      Measure(CellField([&](double d, double y) { return SteadyRidges(wake, 0.0, d, y); }), o);
  // No transverse waves: only the wavelength fails, the angle is still given.
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.message.find("cusp"), std::string::npos) << r.message;
  ASSERT_EQ(r.cusp_points, 2 * o.sections);
  for (const auto& p : r.cusp_points_m)
    EXPECT_NEAR(p[1], wake.CuspLine(p[0]), 0.005) << "cusp point at d = " << p[0] << " m";
  EXPECT_NEAR(r.half_angle_deg, wake.alpha_deg, 0.05);
  EXPECT_LT(r.fit_rms_m, 0.005);
}

TEST(KelvinWake, SkipsASideWhoseEnvelopeStillRisesAtTheBandEdge) {
  // The cusp line leaves a 3.8 m band at d = 9.33 m: at d = 10 m its crest
  // is 0.24 m outside, the envelope rises to the edge above the threshold,
  // and the diverging-wave ridge at 2 m is not the cusp.
  const SyntheticWake wake;
  KelvinWakeOptions o = ProfileOnly();
  o.half_width_m = 3.8;
  const KelvinWakeResult r =
      Measure(CellField([&](double d, double y) { return SteadyRidges(wake, 0.5, d, y); }), o);
  ASSERT_EQ(r.cusp_points, 2 * (o.sections - 1));
  for (const auto& p : r.cusp_points_m) {
    EXPECT_LT(p[0], 9.5);
    EXPECT_NEAR(p[1], wake.CuspLine(p[0]), 0.03) << "cusp point at d = " << p[0] << " m";
  }
  EXPECT_NEAR(r.half_angle_deg, wake.alpha_deg, 0.5);
}

// Airy's function from Bessel functions (Abramowitz & Stegun 10.4.14-15),
// zeta = (2/3) |x|^(3/2).
double Airy(double x) {
  if (std::abs(x) < 1e-9) return 0.355028053887817;
  const double z = std::abs(x), zeta = 2.0 / 3.0 * z * std::sqrt(z);
  if (x > 0) return std::sqrt(z / 3.0) * std::cyl_bessel_k(1.0 / 3.0, zeta) / M_PI;
  return std::sqrt(z) / 3.0 *
         (1.5 * std::cyl_bessel_j(1.0 / 3.0, zeta) - std::sqrt(3.0) / 2.0 * std::cyl_neumann(1.0 / 3.0, zeta));
}

// Near the cusp line the amplitude is Airy's, Ai((|y| - L(d)) / s(d)) with
// the caustic scale s(d) = 0.3 m (d / 2 m)^(1/3); inside its main maximum
// (xi = -1.0188) the envelope is held flat (a single broad hump, as damping
// leaves it). The caustic is the inflection of the outer flank: the
// outer-flank measure finds the cusp line and its angle; the outermost
// maximum lies 1.02 s(d) inside it, and, s growing with d, under-reads the
// angle.
TEST(KelvinWake, OuterFlankFindsTheCausticOfAnAiryProfile) {
  EXPECT_NEAR(Airy(-1.018792972), 0.535656656, 1e-8);
  EXPECT_NEAR(Airy(1.0), 0.135292416, 1e-8);
  const SyntheticWake wake;
  auto scale = [](double d) { return 0.3 * std::cbrt(std::max(d, 0.5) / 2.0); };
  auto eta = [&](double d, double y) {
    const double xi = std::max((std::abs(y) - wake.CuspLine(d)) / scale(d), -1.018792972);
    return wake.amplitude_m * SmoothStep(d) * Airy(xi);
  };
  KelvinWakeOptions o = ProfileOnly();
  o.sections = 41;
  o.cusp = "outer_flank";
  const Eigen::VectorXd field = CellField(eta);
  const KelvinWakeResult flank = Measure(field, o);
  ASSERT_EQ(flank.cusp_points, 2 * o.sections) << flank.message;
  for (const auto& p : flank.cusp_points_m)
    EXPECT_NEAR(p[1], wake.CuspLine(p[0]), 0.03) << "cusp point at d = " << p[0] << " m";
  EXPECT_NEAR(flank.half_angle_deg, wake.alpha_deg, 0.1);
  o.cusp = "outermost_maximum";
  const KelvinWakeResult maximum = Measure(field, o);
  ASSERT_EQ(maximum.cusp_points, 2 * o.sections) << maximum.message;
  // On the hump's flat top, inside the caustic by about its scale.
  for (const auto& p : maximum.cusp_points_m)
    EXPECT_LT(p[1], wake.CuspLine(p[0]) - 0.5 * scale(p[0])) << "maximum at d = " << p[0] << " m";
  EXPECT_LT(maximum.half_angle_deg, wake.alpha_deg - 0.4);
  fmt::print("Airy caustic at {} deg: outer flank {:.3f} deg, outermost maximum {:.3f} deg\n", wake.alpha_deg,
             flank.half_angle_deg, maximum.half_angle_deg);
}

// On the synthetic wake (Gaussian cusp ridge of width sigma, transverse
// waves, the inner decoy, the ripple) the outer flank's inflection lies
// sigma outside the ridge's crest at every distance: the angle is the same.
TEST(KelvinWake, OuterFlankMeasuresTheSyntheticWake) {
  const SyntheticWake wake;
  KelvinWakeOptions o = FineSections();
  o.cusp = "outer_flank";
  const KelvinWakeResult r = Measure(CellField([&](double d, double y) { return wake.Eta(d, y); }), o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(r.half_angle_deg, wake.alpha_deg, 0.5);
  EXPECT_GT(r.cusp_points, o.sections);
  fmt::print("synthetic wake, outer flank: {:.3f} deg ({} points, fit rms {:.3f} m)\n", r.half_angle_deg,
             r.cusp_points, r.fit_rms_m);
}

TEST(KelvinWake, FailsOnAFlatFieldNamingTheReason) {
  for (double level_m : {0.0, 0.01}) {
    SCOPED_TRACE(level_m);
    const KelvinWakeResult r =
        Measure(CellField([&](double, double) { return level_m; }), KelvinWakeOptions{});
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(r.cusp_points, 0);
    EXPECT_EQ(r.crossings, 0);
    EXPECT_NE(r.message.find("only 0 cusp points found (at least 4 needed)"), std::string::npos)
        << r.message;
    EXPECT_NE(r.message.find("only 0 zero crossings"), std::string::npos) << r.message;
  }
}

TEST(KelvinWake, FailsWhenTheSamplesLeaveTheDomain) {
  // Bow at x = -4 m: the window of the section at d = 8 m reaches x = -12.5 m,
  // the track beyond d = 8 m lies past the west side x = -12 m.
  const SyntheticWake wake;
  const KelvinWakeResult r =
      Measure(CellField([&](double d, double y) { return wake.Eta(d - 4.0, y); }),
              KelvinWakeOptions{}, -4.0);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("envelope sample at (x, y) = (-12.5, -0.3) m is outside the domain"),
            std::string::npos)
      << r.message;
  EXPECT_NE(r.message.find("track sample at (x, y) = (-12.02, 0)"), std::string::npos) << r.message;
}

TEST(KelvinWakeOptions, RejectsBadOptionsNamingTheKey) {
  std::string error;
  EXPECT_TRUE(KelvinWakeOptions{}.IsValid(&error)) << error;
  struct Case {
    std::function<void(KelvinWakeOptions&)> set;
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](KelvinWakeOptions& o) { o.d_min_m = -1; },
       "output.kelvin_wake.d_min_m = -1 is out of range [0, 10000]"},
      {[](KelvinWakeOptions& o) { o.d_max_m = 1; },
       "output.kelvin_wake.d_max_m = 1 must exceed d_min_m = 2 and be at most 10000"},
      {[](KelvinWakeOptions& o) { o.sections = 1; },
       "output.kelvin_wake.sections = 1 is out of range [2, 1000]"},
      {[](KelvinWakeOptions& o) { o.y_inner_m = -0.1; },
       "output.kelvin_wake.y_inner_m = -0.1 is out of range [0, 10000]"},
      {[](KelvinWakeOptions& o) { o.half_width_m = 0.2; },
       "output.kelvin_wake.half_width_m = 0.2 must exceed y_inner_m = 0.3 and be at most 10000"},
      {[](KelvinWakeOptions& o) { o.sample_spacing_m = 0; },
       "output.kelvin_wake.sample_spacing_m = 0 is out of range (0, 2.85] (half the shorter of "
       "half_width_m - y_inner_m and d_max_m - d_min_m)"},
      {[](KelvinWakeOptions& o) { o.envelope_window_m = -1; },
       "output.kelvin_wake.envelope_window_m = -1 is out of range [0, 8] (d_max_m - d_min_m)"},
      {[](KelvinWakeOptions& o) { o.threshold = 1; },
       "output.kelvin_wake.threshold = 1 is out of range [0.01, 0.99]"},
      {[](KelvinWakeOptions& o) { o.sample_spacing_m = 1e-4; },
       "output.kelvin_wake.sample_spacing_m = 0.0001 gives 1.03e+10 envelope samples (limit "
       "1e+08)"},
  };
  for (const Case& c : cases) {
    KelvinWakeOptions o;
    c.set(o);
    SCOPED_TRACE(c.message);
    error.clear();
    EXPECT_FALSE(o.IsValid(&error));
    EXPECT_EQ(error, c.message);
    // The measurement refuses them with the same message.
    const KelvinWakeResult r = Measure(Eigen::VectorXd::Zero(TestDomain().mesh.num_cells()), o);
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(r.message, c.message);
  }
}

}  // namespace
}  // namespace rowflow
