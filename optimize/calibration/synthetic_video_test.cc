// Synthetic video (optimize/calibration/synthetic_video.h): the observation
// operator's frame transformation and time interpolation, the frame times,
// the masks and the noise's statistics.
#include "optimize/calibration/synthetic_video.h"

#include <gtest/gtest.h>

#include <cmath>

#include "solver/mesh/rectangle_mesh.h"

namespace rowflow::calibration {
namespace {

struct Domain {
  Mesh mesh;
  PointLocator locator;
  explicit Domain(double spacing)
      : mesh([&] {
          RectangleMeshOptions o;
          o.x_min_m = -6.0;
          o.x_max_m = 6.0;
          o.y_min_m = -3.0;
          o.y_max_m = 3.0;
          o.spacing_m = spacing;
          return MakeRectangleMesh(o);
        }()),
        locator(mesh) {}
  Eigen::VectorXd Field(const std::function<double(double, double)>& f) const {
    Eigen::VectorXd e(mesh.num_cells());
    for (int i = 0; i < mesh.num_cells(); ++i) e[i] = f(mesh.cell_centroid(i).x(), mesh.cell_centroid(i).y());
    return e;
  }
};

VideoOptions Clean() {
  VideoOptions o;
  o.x_min_m = -2.0;
  o.x_max_m = 2.0;
  o.y_min_m = -1.0;
  o.y_max_m = 1.0;
  o.pixel_m = 0.1;
  o.glare_patches = 0;
  o.hull_margin_m = 0.0;  // with a zero hull: nothing masked
  o.frame_rate_hz = 10.0;
  return o;
}

BoatTrackPoint Boat(double t, double surge, double hull_x) {
  BoatTrackPoint b;
  b.time_s = t;
  b.surge_m = surge;
  b.hull_x_model_m = hull_x;
  return b;
}

TEST(SyntheticVideo, SamplesTheModelInTheDataFrameWithTimeInterpolation) {
  const Domain d(0.05);
  // A smooth field in model coordinates; the boat-fixed model has its hull
  // at x0 = 1 m, the boat has surged 10.3 m: the earth-fixed video at x
  // sees the model at x + 1 - 10.3 (+ its own offset of 9 m below).
  auto f = [](double x, double y) { return 0.01 * std::sin(1.3 * x) * std::cos(0.7 * y); };
  VideoOptions o = Clean();
  o.x_min_m = 7.0;
  o.x_max_m = 11.0;
  VideoSynthesizer v(d.mesh, d.locator, o, /*model_boat_fixed=*/true, /*x0_m=*/1.0, 0.0, 0.0);
  const Eigen::VectorXd eta0 = d.Field(f), eta1 = 2.0 * eta0;
  // One step from t = 0.05 to 0.13 s: the frame at 0.1 s, w = 5/8.
  v.AddStep(Boat(0.05, 10.0, 1.0), eta0, Boat(0.13, 10.8, 1.0), eta1);
  const WaveFrames fr = v.Frames();
  ASSERT_EQ(fr.nt(), 1u);
  EXPECT_DOUBLE_EQ(fr.time_s[0], 0.1);
  EXPECT_EQ(fr.nx(), 40u);
  EXPECT_EQ(fr.ny(), 20u);
  EXPECT_NEAR(v.Track()[0].surge_m, 10.5, 1e-12);
  EXPECT_EQ(fr.ValidPixels(0), fr.nx() * fr.ny());
  double worst = 0.0;
  for (size_t j = 0; j < fr.ny(); ++j)
    for (size_t i = 0; i < fr.nx(); ++i) {
      const double xm = fr.x_m[i] + 1.0 - 10.5;
      const double expected = (1 + 5.0 / 8.0) * f(xm, fr.y_m[j]);
      worst = std::max(worst, std::abs(fr.eta(0, j, i) - expected));
    }
  // The P1 reconstruction of cell values: second order in the spacing.
  EXPECT_LT(worst, 0.01 * 1.3 * 1.3 * 0.05 * 0.05);
  // The transformation for every pairing of frames.
  EXPECT_DOUBLE_EQ(v.ModelPoint(8.0, 0.5, 10.5).x(), 8.0 + 1.0 - 10.5);
  VideoOptions boat = Clean();
  boat.frame = "boat_fixed";
  EXPECT_DOUBLE_EQ(VideoSynthesizer(d.mesh, d.locator, boat, true, 1.0, 0, 0).ModelPoint(-0.5, 0, 9).x(), 0.5);
  EXPECT_DOUBLE_EQ(VideoSynthesizer(d.mesh, d.locator, boat, false, 0.0, 0, 0).ModelPoint(-0.5, 0, 3).x(), 2.5);
  EXPECT_DOUBLE_EQ(VideoSynthesizer(d.mesh, d.locator, Clean(), false, 0.0, 0, 0).ModelPoint(-0.5, 0, 3).x(), -0.5);
}

TEST(SyntheticVideo, TakesEveryFrameTimeOnceAcrossSteps) {
  const Domain d(0.25);
  VideoSynthesizer v(d.mesh, d.locator, Clean(), false, 0.0, 0.0, 0.0);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(d.mesh.num_cells());
  // Steps of 0.03 s over [0, 1] s at 10 Hz: frames 0, 0.1, ..., 1.0 (the
  // last step includes its end).
  const int n = 34;
  for (int k = 0; k < n; ++k) {
    const double t0 = k / double(n), t1 = (k + 1) / double(n);
    v.AddStep(Boat(t0, 0, 0), zero, Boat(t1, 0, 0), zero, k + 1 == n);
  }
  const WaveFrames f = v.Frames();
  ASSERT_EQ(f.nt(), 11u);
  for (size_t k = 0; k < f.nt(); ++k) EXPECT_NEAR(f.time_s[k], 0.1 * k, 1e-12);
}

TEST(SyntheticVideo, MasksTheHullGlareAndPixelsOutsideTheDomain) {
  const Domain d(0.25);
  VideoOptions o = Clean();
  o.x_min_m = 4.0;  // the view reaches x = 8 m, the domain ends at 6 m
  o.x_max_m = 8.0;
  o.glare_patches = 1;
  o.glare_radius_m = 0.3;
  o.hull_margin_m = 0.1;
  // Earth-frame model, hull of 1 m x 0.4 m at x = 5 m.
  VideoSynthesizer v(d.mesh, d.locator, o, false, 0.0, 1.0, 0.4);
  const Eigen::VectorXd one = Eigen::VectorXd::Ones(d.mesh.num_cells());
  v.AddStep(Boat(0.0, 0, 5.0), one, Boat(0.05, 0, 5.0), one);
  const WaveFrames f = v.Frames();
  ASSERT_EQ(f.nt(), 1u);
  size_t outside = 0, hull = 0, glare = 0, valid = 0;
  for (size_t j = 0; j < f.ny(); ++j)
    for (size_t i = 0; i < f.nx(); ++i) {
      const double x = f.x_m[i], y = f.y_m[j];
      const bool in_hull = std::abs(x - 5.0) <= 0.6 && std::abs(y) <= 0.3;
      const bool out = x > 6.0;
      const bool nan = std::isnan(f.eta(0, j, i));
      if (out) {
        ++outside;
        EXPECT_TRUE(nan) << x;
      } else if (in_hull) {
        ++hull;
        EXPECT_TRUE(nan) << x << ", " << y;
      } else if (nan) {
        ++glare;
      } else {
        ++valid;
        EXPECT_NEAR(f.eta(0, j, i), 1.0, 1e-12);
      }
    }
  EXPECT_EQ(outside, 20u * 20u);
  EXPECT_EQ(hull, 12u * 6u);
  // One patch of 0.3 m: about pi 0.09 / 0.01 = 28 pixels (fewer where it
  // overlaps the hull or leaves the view).
  EXPECT_GT(glare, 0u);
  EXPECT_LE(glare, 32u);
  EXPECT_EQ(f.ValidPixels(0), valid);
}

TEST(SyntheticVideo, AddsNoiseOfTheStatedDeviationDeterministically) {
  const Domain d(0.25);
  VideoOptions o = Clean();
  o.noise_m = 0.004;
  o.seed = 17;
  VideoSynthesizer v(d.mesh, d.locator, o, false, 0.0, 0.0, 0.0);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(d.mesh.num_cells());
  for (int k = 0; k < 10; ++k) v.AddStep(Boat(0.1 * k, 0, 0), zero, Boat(0.1 * (k + 1), 0, 0), zero);
  const WaveFrames a = v.Frames(), b = v.Frames();
  ASSERT_EQ(a.nt(), 10u);
  double s = 0, s2 = 0;
  for (double e : a.eta_m) {
    s += e;
    s2 += e * e;
  }
  const double n = a.eta_m.size(), mean = s / n, sd = std::sqrt(s2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4 * 0.004 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.004, 0.03 * 0.004);
  EXPECT_EQ(a.eta_m, b.eta_m);
  EXPECT_EQ(a.standard_deviation_m, 0.004);
}

TEST(VideoOptions, RejectsBadOptionsNamingTheKey) {
  auto error = [](VideoOptions o) {
    std::string e;
    EXPECT_FALSE(o.IsValid(&e));
    return e;
  };
  VideoOptions o = Clean();
  o.frame_rate_hz = 0.0;
  EXPECT_NE(error(o).find("video.frame_rate_hz = 0"), std::string::npos);
  o = Clean();
  o.pixel_m = 5.0;
  EXPECT_NE(error(o).find("video.pixel_m = 5"), std::string::npos);
  o = Clean();
  o.frame = "camera";
  EXPECT_NE(error(o).find("video.frame = \"camera\""), std::string::npos);
  o = Clean();
  o.x_max_m = o.x_min_m;
  EXPECT_NE(error(o).find("field of view"), std::string::npos);
  o = Clean();
  o.noise_m = -1;
  EXPECT_NE(error(o).find("video.noise_m = -1"), std::string::npos);
}

}  // namespace
}  // namespace rowflow::calibration
