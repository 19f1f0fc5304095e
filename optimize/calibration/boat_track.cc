#include "optimize/calibration/boat_track.h"

#include <limits>

#include "solver/io/csv_reader.h"

namespace rowflow::calibration {

BoatTrack ReadBoatTrack(const std::string& path) {
  const io::CsvColumns t =
      io::ReadCsvColumns(path, {"time_s", "surge_m", "heave_m", "pitch_rad"}, "the boat track", 2);
  t.RequireIncreasing("time_s");
  return {t["time_s"], t["surge_m"], t["heave_m"], t["pitch_rad"]};
}

TrackObservation::TrackObservation(BoatTrack track) : track_(std::move(track)) {
  data_.resize(num_observations());
  for (size_t k = 0; k < track_.size(); ++k) {
    data_[3 * k] = track_.surge_m[k];
    data_[3 * k + 1] = track_.heave_m[k];
    data_[3 * k + 2] = track_.pitch_rad[k];
  }
  Begin();
}

void TrackObservation::Begin() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  values_ = tangent_ = rate_ = Eigen::VectorXd::Constant(num_observations(), nan);
  has_previous_ = has_before_ = false;
  next_ = 0;
}

void TrackObservation::AddLevel(double t, const Eigen::Vector3d& q, const Eigen::Vector3d* d_q) {
  Level level{t, q, d_q ? *d_q : Eigen::Vector3d::Zero()};
  if (has_previous_) {
    while (next_ < track_.size() && track_.time_s[next_] + time_offset_s_ < previous_.t) ++next_;
    while (next_ < track_.size() && track_.time_s[next_] + time_offset_s_ < t) {
      Sample(next_, previous_, level, (track_.time_s[next_] + time_offset_s_ - previous_.t) / (t - previous_.t));
      ++next_;
    }
  }
  before_ = previous_;
  has_before_ = has_previous_;
  previous_ = level;
  has_previous_ = true;
}

void TrackObservation::Finish() {
  if (!has_previous_) return;
  while (next_ < track_.size() && track_.time_s[next_] + time_offset_s_ < previous_.t) ++next_;
  while (next_ < track_.size() && track_.time_s[next_] + time_offset_s_ <= previous_.t + 1e-12) {
    // The last level: its value and tangent, the last interval's rate.
    if (has_before_)
      Sample(next_, before_, previous_, 1.0);
    else
      Sample(next_, previous_, previous_, 0.0);
    ++next_;
  }
}

void TrackObservation::Sample(size_t k, const Level& a, const Level& b, double w) {
  const double dt = b.t - a.t;
  for (int c = 0; c < kComponents; ++c) {
    values_[3 * k + c] = (1 - w) * a.q[c] + w * b.q[c];
    tangent_[3 * k + c] = (1 - w) * a.d_q[c] + w * b.d_q[c];
    rate_[3 * k + c] = dt > 0 ? (b.q[c] - a.q[c]) / dt : 0.0;
  }
}

}  // namespace rowflow::calibration
