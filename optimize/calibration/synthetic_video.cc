#include "optimize/calibration/synthetic_video.h"

#include <fmt/format.h>

#include <cmath>
#include <algorithm>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>

#include "solver/model/scull_run.h"

namespace rowflow::calibration {

namespace {
// Pixel centres of [lo, hi] at spacing p.
std::vector<double> Centres(double lo, double hi, double p) {
  std::vector<double> c;
  const int n = static_cast<int>(std::floor((hi - lo) / p + 1e-9));
  for (int i = 0; i < n; ++i) c.push_back(lo + (i + 0.5) * p);
  return c;
}
}  // namespace

bool VideoOptions::IsValid(std::string* error) const {
  auto fail = [&](std::string m) {
    *error = std::move(m);
    return false;
  };
  if (!IsKnownFrame(frame))
    return fail(fmt::format("video.frame = \"{}\" is not one of \"earth_fixed\", \"boat_fixed\"", frame));
  if (!(x_max_m > x_min_m) || !(y_max_m > y_min_m) || !std::isfinite(x_min_m) || !std::isfinite(x_max_m) ||
      !std::isfinite(y_min_m) || !std::isfinite(y_max_m))
    return fail(fmt::format("video field of view [{}, {}] x [{}, {}] m must have x_max_m > x_min_m and "
                            "y_max_m > y_min_m",
                            x_min_m, x_max_m, y_min_m, y_max_m));
  const double shorter = std::min(x_max_m - x_min_m, y_max_m - y_min_m);
  if (!(pixel_m > 0 && pixel_m <= shorter))
    return fail(fmt::format("video.pixel_m = {} is out of range (0, {}] (the field of view's shorter side)",
                            pixel_m, shorter));
  if ((x_max_m - x_min_m) / pixel_m * (y_max_m - y_min_m) / pixel_m > 4e6)
    return fail(fmt::format("video.pixel_m = {} gives more than 4e6 pixels per frame", pixel_m));
  if (!(frame_rate_hz >= 0.1 && frame_rate_hz <= 1000))
    return fail(fmt::format("video.frame_rate_hz = {} is out of range [0.1, 1000] (stereo video: 10-25)",
                            frame_rate_hz));
  if (!(start_s >= 0 && std::isfinite(start_s)))
    return fail(fmt::format("video.start_s = {} must be >= 0", start_s));
  if (!(max_frames >= 1 && max_frames <= 1000000))
    return fail(fmt::format("video.max_frames = {} is out of range [1, 1000000]", max_frames));
  if (!(hull_margin_m >= 0 && hull_margin_m <= 100))
    return fail(fmt::format("video.hull_margin_m = {} is out of range [0, 100]", hull_margin_m));
  if (!(glare_patches >= 0 && glare_patches <= 1000))
    return fail(fmt::format("video.glare_patches = {} is out of range [0, 1000]", glare_patches));
  if (!(glare_radius_m >= 0 && glare_radius_m <= 100))
    return fail(fmt::format("video.glare_radius_m = {} is out of range [0, 100]", glare_radius_m));
  if (!(noise_m >= 0 && noise_m <= 10))
    return fail(fmt::format("video.noise_m = {} is out of range [0, 10]", noise_m));
  return true;
}

VideoSynthesizer::VideoSynthesizer(const Mesh& mesh, const PointLocator& locator, const VideoOptions& options,
                                   bool model_boat_fixed, double x0_m, double hull_length_m,
                                   double hull_breadth_m)
    : mesh_(mesh),
      sampler_(mesh, locator),
      o_(options),
      map_{options.frame == "earth_fixed", model_boat_fixed, x0_m},
      half_length_m_(0.5 * hull_length_m),
      half_breadth_m_(0.5 * hull_breadth_m) {
  std::string error;
  if (!o_.IsValid(&error)) throw std::invalid_argument(error);
  x_ = Centres(o_.x_min_m, o_.x_max_m, o_.pixel_m);
  y_ = Centres(o_.y_min_m, o_.y_max_m, o_.pixel_m);
  std::mt19937_64 rng(o_.seed);
  std::uniform_real_distribution<double> ux(o_.x_min_m, o_.x_max_m), uy(o_.y_min_m, o_.y_max_m);
  for (int k = 0; k < o_.glare_patches; ++k) {
    const double gx = ux(rng);
    glare_.push_back({gx, uy(rng)});
  }
}

Eigen::Vector2d VideoSynthesizer::ModelPoint(double x, double y, double surge) const {
  return {map_.ModelX(x, surge), y};
}

void VideoSynthesizer::AddStep(const BoatTrackPoint& b0, const Eigen::VectorXd& eta0, const BoatTrackPoint& b1,
                               const Eigen::VectorXd& eta1, bool last) {
  const double t0 = b0.time_s, t1 = b1.time_s;
  if (!(t1 > t0)) return;
  auto frame_time = [&](int k) { return o_.start_s + k / o_.frame_rate_hz; };
  auto due = [&](int k) {
    const double t = frame_time(k);
    return k < o_.max_frames && t >= t0 - 1e-12 && (t < t1 - 1e-12 || (last && t <= t1 + 1e-12));
  };
  while (next_frame_ < o_.max_frames && frame_time(next_frame_) < t0 - 1e-12) ++next_frame_;
  if (!due(next_frame_)) return;
  const Eigen::VectorXd n0 = sampler_.NodalValues(eta0), n1 = sampler_.NodalValues(eta1);
  while (due(next_frame_)) {
    const double t = frame_time(next_frame_);
    const double w = std::clamp((t - t0) / (t1 - t0), 0.0, 1.0);
    BoatTrackPoint b;
    b.time_s = t;
    b.surge_m = (1 - w) * b0.surge_m + w * b1.surge_m;
    b.heave_m = (1 - w) * b0.heave_m + w * b1.heave_m;
    b.pitch_rad = (1 - w) * b0.pitch_rad + w * b1.pitch_rad;
    b.hull_x_model_m = (1 - w) * b0.hull_x_model_m + w * b1.hull_x_model_m;
    b.hull_y_model_m = (1 - w) * b0.hull_y_model_m + w * b1.hull_y_model_m;
    SampleFrame(t, b, n0, n1, w);
    ++next_frame_;
  }
}

void VideoSynthesizer::SampleFrame(double t, const BoatTrackPoint& boat, const Eigen::VectorXd& n0,
                                   const Eigen::VectorXd& n1, double w) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double r2 = o_.glare_radius_m * o_.glare_radius_m;
  int hint = -1;
  for (double y : y_)
    for (double x : x_) {
      bool masked = false;
      for (const auto& g : glare_) masked |= (x - g[0]) * (x - g[0]) + (y - g[1]) * (y - g[1]) <= r2;
      const Eigen::Vector2d p = ModelPoint(x, y, boat.surge_m);
      masked |= std::abs(p.x() - boat.hull_x_model_m) <= half_length_m_ + o_.hull_margin_m &&
                std::abs(p.y() - boat.hull_y_model_m) <= half_breadth_m_ + o_.hull_margin_m;
      if (masked) {
        eta_m_.push_back(nan);
        continue;
      }
      int h0 = hint;
      const std::optional<double> a = sampler_.Sample(n0, p, &h0);
      if (!a) {
        eta_m_.push_back(nan);
        continue;
      }
      hint = h0;
      const double b = *sampler_.Sample(n1, p, &h0);
      eta_m_.push_back((1 - w) * *a + w * b);
    }
  time_s_.push_back(t);
  track_.push_back(boat);
}

void AddFrameNoise(WaveFrames* f, double noise_m, std::uint64_t seed) {
  f->standard_deviation_m = noise_m;
  if (!(noise_m > 0)) return;
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::normal_distribution<double> noise(0.0, noise_m);
  for (double& v : f->eta_m)
    if (!std::isnan(v)) v += noise(rng);
}

WaveFrames VideoSynthesizer::CleanFrames() const {
  WaveFrames f;
  f.frame = o_.frame;
  f.time_s = time_s_;
  f.x_m = x_;
  f.y_m = y_;
  f.eta_m = eta_m_;
  return f;
}

WaveFrames VideoSynthesizer::Frames() const {
  WaveFrames f = CleanFrames();
  AddFrameNoise(&f, o_.noise_m, o_.seed);
  return f;
}

SynthesizedVideo SynthesizeScullVideo(const CaseConfig& config, const VideoOptions& video,
                                      const ScullObserver& observer) {
  if (!config.scull || config.scull->mode != "flow")
    throw std::invalid_argument("synthesize: the case must be a scull case in flow mode (scull.mode = \"flow\")");
  ScullModel model(config);
  const FlowCase& fc = *model.flow_case();
  const Eigen::Vector2d lo = model.hull_shape().footprint_min_m(), hi = model.hull_shape().footprint_max_m();
  VideoSynthesizer synth(fc.mesh(), fc.step().locator(), video, config.frame == "boat_fixed", config.motion.x0_m,
                         hi.x() - lo.x(), hi.y() - lo.y());
  auto point = [&](const ScullState& s) {
    BoatTrackPoint b;
    b.time_s = s.time_s;
    b.surge_m = s.q[0];
    b.heave_m = s.q[1];
    b.pitch_rad = s.q[2];
    const HullPose pose = model.PoseOf(s.q);
    b.hull_x_model_m = pose.x_m;
    b.hull_y_model_m = pose.y_m;
    return b;
  };
  SynthesizedVideo out;
  const ScullStepHook hook = [&](int, const ScullState& before, const ScullState& after, const ScullStepRecord&,
                                 const ScullStepTrace&, std::string*) {
    synth.AddStep(point(before), before.flow.eta_m, point(after), after.flow.eta_m);
    ++out.steps;
    return true;
  };
  const ScullRunSummary sum = RunScull(model, observer, nullptr, nullptr, hook);
  if (!sum.ok()) throw std::runtime_error("synthesize: the run failed: " + sum.message);
  out.frames = synth.Frames();
  out.clean = synth.CleanFrames();
  out.track = synth.Track();
  return out;
}

}  // namespace rowflow::calibration
