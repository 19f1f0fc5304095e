#include "optimize/calibration/observation_operator.h"

#include <cmath>
#include <limits>

namespace rowflow::calibration {

ObservationOperator::ObservationOperator(const Mesh& mesh, const PointLocator& locator, const WaveFrames& data,
                                         bool model_boat_fixed, double x0_m)
    : mesh_(mesh),
      locator_(locator),
      sampler_(mesh, locator),
      map_{data.frame == "earth_fixed", model_boat_fixed, x0_m},
      frame_time_s_(data.time_s) {
  std::vector<double> collected;
  for (size_t t = 0; t < data.nt(); ++t) {
    std::vector<Eigen::Vector2d> points;
    std::vector<std::array<int, 2>> index;
    std::vector<double> values;
    for (size_t j = 0; j < data.ny(); ++j)
      for (size_t i = 0; i < data.nx(); ++i) {
        const double e = data.eta(t, j, i);
        if (std::isnan(e)) continue;
        points.emplace_back(data.x_m[i], data.y_m[j]);
        index.push_back({static_cast<int>(i), static_cast<int>(j)});
        values.push_back(e);
      }
    AddFrame(points, index, values, &collected);
  }
  FinishFrames(collected);
}

ObservationOperator::ObservationOperator(const Mesh& mesh, const PointLocator& locator,
                                         const WaveGaugeSeries& gauges, bool model_boat_fixed, double x0_m)
    : mesh_(mesh),
      locator_(locator),
      sampler_(mesh, locator),
      map_{gauges.frame == "earth_fixed", model_boat_fixed, x0_m},
      frame_time_s_(gauges.time_s) {
  std::vector<double> collected;
  for (size_t t = 0; t < gauges.nt(); ++t) {
    std::vector<Eigen::Vector2d> points;
    std::vector<std::array<int, 2>> index;
    std::vector<double> values;
    for (size_t g = 0; g < gauges.ng(); ++g) {
      const double e = gauges.eta_m[t * gauges.ng() + g];
      if (std::isnan(e)) continue;
      points.emplace_back(gauges.gauges[g].x_m, gauges.gauges[g].y_m);
      index.push_back({static_cast<int>(g), 0});
      values.push_back(e);
    }
    AddFrame(points, index, values, &collected);
  }
  FinishFrames(collected);
}

void ObservationOperator::AddFrame(const std::vector<Eigen::Vector2d>& points,
                                   const std::vector<std::array<int, 2>>& index, const std::vector<double>& values,
                                   std::vector<double>* data) {
  const size_t frame = frame_begin_.size();
  frame_begin_.push_back(pixel_frame_.size());
  for (size_t k = 0; k < points.size(); ++k) {
    pixel_frame_.push_back(frame);
    pixel_.push_back(points[k]);
    pixel_index_.push_back(index[k]);
    data->push_back(values[k]);
  }
}

void ObservationOperator::FinishFrames(const std::vector<double>& data) {
  frame_begin_.push_back(pixel_frame_.size());
  data_ = Eigen::Map<const Eigen::VectorXd>(data.data(), static_cast<Eigen::Index>(data.size()));
  Begin();
}

void ObservationOperator::Begin() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  values_ = Eigen::VectorXd::Constant(num_observations(), nan);
  tangent_ = Eigen::VectorXd::Constant(num_observations(), nan);
  rate_ = Eigen::VectorXd::Constant(num_observations(), nan);
  cell_.assign(num_observations(), -1);
  has_previous_ = has_before_ = false;
  next_frame_ = 0;
}

int ObservationOperator::uncovered() const {
  int n = 0;
  for (Eigen::Index k = 0; k < values_.size(); ++k) n += std::isnan(values_[k]);
  return n;
}

void ObservationOperator::AddLevel(double t, const Eigen::VectorXd& eta, double surge, const Eigen::VectorXd* d_eta,
                                   double d_surge) {
  Level level;
  level.t = t;
  level.surge = surge;
  level.d_surge = d_surge;
  level.nodal = sampler_.NodalValues(eta);
  if (d_eta) {
    level.d_nodal = sampler_.NodalValues(*d_eta);
    level.tangent = true;
  }
  if (has_previous_) {
    while (next_frame_ < frame_time_s_.size() && FrameTime(next_frame_) < previous_.t) ++next_frame_;
    while (next_frame_ < frame_time_s_.size() && FrameTime(next_frame_) < t) {
      const double w = (FrameTime(next_frame_) - previous_.t) / (t - previous_.t);
      Sample(next_frame_, previous_, level, w);
      ++next_frame_;
    }
  }
  before_ = std::move(previous_);
  has_before_ = has_previous_;
  previous_ = std::move(level);
  has_previous_ = true;
}

void ObservationOperator::Finish() {
  if (!has_previous_) return;
  while (next_frame_ < frame_time_s_.size() && FrameTime(next_frame_) < previous_.t) ++next_frame_;
  while (next_frame_ < frame_time_s_.size() && FrameTime(next_frame_) <= previous_.t + 1e-12) {
    // The last level: its values, the last interval's rate.
    if (has_before_)
      Sample(next_frame_, before_, previous_, 1.0);
    else
      Sample(next_frame_, previous_, previous_, 0.0);
    ++next_frame_;
  }
}

void ObservationOperator::Sample(size_t frame, const Level& a, const Level& b, double w) {
  const double surge = (1 - w) * a.surge + w * b.surge;
  const double d_surge = (1 - w) * a.d_surge + w * b.d_surge;
  int hint = -1;
  for (size_t k = frame_begin_[frame]; k < frame_begin_[frame + 1]; ++k) {
    const Eigen::Vector2d p(map_.ModelX(pixel_[k].x(), surge), pixel_[k].y());
    const PointLocator::Walk walk = hint >= 0 ? locator_.Locate(hint, p) : locator_.LocateFromScratch(p);
    if (!walk.inside) continue;  // off the model's domain: stays NaN
    hint = walk.cell;
    cell_[k] = walk.cell;
    const Eigen::Vector3d bc = locator_.Barycentric(walk.cell, p);
    const auto& t = mesh_.cell_nodes(walk.cell);
    auto at = [&](const Eigen::VectorXd& n) { return bc[0] * n[t[0]] + bc[1] * n[t[1]] + bc[2] * n[t[2]]; };
    values_[k] = (1 - w) * at(a.nodal) + w * at(b.nodal);
    const Eigen::Vector2d grad = (1 - w) * sampler_.Gradient(a.nodal, walk.cell) + w * sampler_.Gradient(b.nodal, walk.cell);
    const double dt = b.t - a.t;
    rate_[k] = dt > 0 ? (at(b.nodal) - at(a.nodal) + grad.x() * map_.ModelXPerSurge() * (b.surge - a.surge)) / dt : 0.0;
    if (a.tangent && b.tangent)
      tangent_[k] = (1 - w) * at(a.d_nodal) + w * at(b.d_nodal) + grad.x() * map_.ModelXPerSurge() * d_surge;
  }
}

ScullRunSummary ObserveScullRun(ScullModel& model, ObservationOperator* op, TrackObservation* track,
                                ObservationOperator* gauges) {
  op->Begin();
  if (track) track->Begin();
  if (gauges) gauges->Begin();
  bool first = true;
  const auto add = [&](const ScullState& s) {
    op->AddLevel(s.time_s, s.flow.eta_m, s.q[0]);
    if (track) track->AddLevel(s.time_s, Eigen::Vector3d(s.q[0], s.q[1], s.q[2]));
    if (gauges) gauges->AddLevel(s.time_s, s.flow.eta_m, s.q[0]);
  };
  const ScullStepHook hook = [&](int, const ScullState& before, const ScullState& after, const ScullStepRecord&,
                                 const ScullStepTrace&, std::string*) {
    if (first) add(before);
    first = false;
    add(after);
    return true;
  };
  const ScullRunSummary sum = RunScull(model, nullptr, nullptr, nullptr, hook);
  if (sum.ok()) {
    op->Finish();
    if (track) track->Finish();
    if (gauges) gauges->Finish();
  }
  return sum;
}

}  // namespace rowflow::calibration
