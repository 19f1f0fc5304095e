#include "optimize/calibration/wave_calibration.h"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <Eigen/SVD>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>

#include "adjoint/scull_sweep.h"
#include "optimize/calibration/observation_operator.h"
#include "optimize/calibration/point_store.h"
#include "solver/model/scull_run.h"
#include "solver/io/memory_use.h"

namespace rowflow::calibration {

bool IsNuisanceParameter(const std::string& name) {
  return name == "data.time_offset_s" || name == "data.datum_offset_m";
}

std::string CalibrationParameterUnit(const std::string& name) {
  if (name == "flow.chezy_m05_s") return "m^0.5/s";
  if (name == "data.time_offset_s") return "s";
  if (name == "data.datum_offset_m") return "m";
  return "1";
}

bool CalibrationParameterRange(const std::string& name, double* lower, double* upper) {
  struct Range {
    const char* name;
    double lower, upper;
  };
  static constexpr Range kRanges[] = {{"flow.chezy_m05_s", 1.0, 1000.0},
                                      {"drag.friction_scale", 1e-3, 1.0},
                                      {"drag.ittc_b", 0.5, 5.0},
                                      {"data.time_offset_s", -10.0, 10.0},
                                      {"data.datum_offset_m", -1.0, 1.0}};
  for (const Range& r : kRanges)
    if (name == r.name) {
      *lower = r.lower;
      *upper = r.upper;
      return true;
    }
  return false;
}

double CalibrationParameterValue(const CaseConfig& c, const std::string& name) {
  if (IsNuisanceParameter(name)) return 0.0;
  if (name == "flow.chezy_m05_s") return c.flow.chezy_m05_s;
  if (!c.scull) throw std::invalid_argument("calibration: the case has no [boat]: not a scull case");
  if (name == "drag.friction_scale") return (1.0 + c.scull->drag.form_factor_k) * c.scull->drag.ittc_a;
  if (name == "drag.ittc_b") return c.scull->drag.ittc_b;
  throw std::invalid_argument(fmt::format(
      "calibration parameter \"{}\" is not one of flow.chezy_m05_s, drag.friction_scale, drag.ittc_b, "
      "data.time_offset_s, data.datum_offset_m",
      name));
}

CaseConfig WithCalibrationParameter(CaseConfig c, const std::string& name, double value) {
  CalibrationParameterValue(c, name);  // the name's check
  if (name == "flow.chezy_m05_s") c.flow.chezy_m05_s = value;
  if (name == "drag.friction_scale") c.scull->drag.ittc_a = value / (1.0 + c.scull->drag.form_factor_k);
  if (name == "drag.ittc_b") c.scull->drag.ittc_b = value;
  return c;
}

bool CalibrationOptions::IsValid(std::string* error) const {
  if (!(sigma_m >= 0 && std::isfinite(sigma_m))) {
    *error = fmt::format("calibration.sigma_m = {} must be >= 0", sigma_m);
    return false;
  }
  if (!(max_iterations >= 1 && max_iterations <= 1000)) {
    *error = fmt::format("calibration.max_iterations = {} is out of range [1, 1000]", max_iterations);
    return false;
  }
  if (!(identifiability_threshold > 0 && identifiability_threshold < 1)) {
    *error = fmt::format("calibration.identifiability_threshold = {} is out of range (0, 1)",
                         identifiability_threshold);
    return false;
  }
  if (loss != "none" && loss != "huber" && loss != "cauchy") {
    *error = fmt::format("calibration.loss = \"{}\" is not one of none, huber, cauchy", loss);
    return false;
  }
  if (!(loss_scale > 0 && loss_scale <= 100)) {
    *error = fmt::format("calibration.loss_scale = {} is out of range (0, 100] standard deviations", loss_scale);
    return false;
  }
  return true;
}

bool GaugeData::IsValid(std::string* error) const {
  if (!(sigma_m > 0 && std::isfinite(sigma_m))) {
    *error = fmt::format("gauges.sigma_m = {} must be > 0", sigma_m);
    return false;
  }
  if (series.ng() == 0 || series.nt() == 0) {
    *error = "gauges: no gauge or no sample";
    return false;
  }
  return true;
}

bool TrackData::IsValid(std::string* error) const {
  const auto bad = [&](const char* key, double v) {
    *error = fmt::format("track.{} = {} must be >= 0 and finite (0: the component is not used)", key, v);
    return false;
  };
  if (!(sigma_surge_m >= 0 && std::isfinite(sigma_surge_m))) return bad("sigma_surge_m", sigma_surge_m);
  if (!(sigma_heave_m >= 0 && std::isfinite(sigma_heave_m))) return bad("sigma_heave_m", sigma_heave_m);
  if (!(sigma_pitch_rad >= 0 && std::isfinite(sigma_pitch_rad))) return bad("sigma_pitch_rad", sigma_pitch_rad);
  if (sigma_surge_m == 0 && sigma_heave_m == 0 && sigma_pitch_rad == 0) {
    *error = "track: every component's standard deviation is 0: nothing of the track would be used";
    return false;
  }
  if (track.size() < 2) {
    *error = fmt::format("track: {} samples, at least 2 needed", track.size());
    return false;
  }
  return true;
}

namespace {

// The relative singular value below which DiscretizationBias treats a
// direction as undetermined (CalibrationOptions' default threshold).
constexpr double kIdentifiableRelativeSingularValue = 1e-4;

// Runs the model at theta = scale .* z, once per point for the residuals
// and, when asked, one tangent sweep per model parameter for the Jacobian
// (the nuisance parameters' columns need none). Residual rows: the wave
// observations (ObservationOperator order), then the used track
// components.
class Evaluator {
 public:
  Evaluator(const CaseConfig& base, const WaveFrames& data, const std::vector<CalibrationParameter>& p,
            Eigen::VectorXd scale, double sigma, const TrackData* track, const GaugeData* gauges = nullptr)
      : base_(base), data_(data), params_(p), scale_(std::move(scale)), sigma_(sigma),
        geometry_(std::make_unique<ScullModel>(base_)) {
    const ScullModel& model = *geometry_;
    const FlowCase& fc = *model.flow_case();
    op_ = std::make_unique<ObservationOperator>(fc.mesh(), fc.step().locator(), data_,
                                                base_.frame == "boat_fixed", base_.motion.x0_m);
    // The data times the run covers at every time offset within its bounds
    // (a sample dropping in or out of the run as the offset moves would
    // make the cost jump by its whole share): [t0 - tau_lower, t1 - tau_upper].
    double tau_lower = 0.0, tau_upper = 0.0;
    for (const CalibrationParameter& q : params_)
      if (q.name == "data.time_offset_s") {
        tau_lower = q.lower;
        tau_upper = q.upper;
      }
    const double t0 = model.InitialState().time_s;
    const double t1 = t0 + base_.scull->fixed_strokes * base_.scull->crew.stroke.period_s();
    const auto inside = [&](double t) { return t + tau_lower >= t0 - 1e-12 && t + tau_upper <= t1 + 1e-12; };
    for (int k = 0; k < m_waves(); ++k) {
      used_.push_back(inside(data_.time_s[op_->frame_of(k)]));
      outside_window += !used_.back();
    }
    if (track) {
      track_ = std::make_unique<TrackObservation>(track->track);
      const double sig[3] = {track->sigma_surge_m, track->sigma_heave_m, track->sigma_pitch_rad};
      for (int k = 0; k < track_->num_observations(); ++k)
        if (sig[k % 3] > 0) {
          track_rows_.push_back(k);
          track_sigma_.push_back(sig[k % 3]);
          used_.push_back(inside(track->track.time_s[k / 3]));
          outside_window += !used_.back();
        }
    }
    if (gauges) {  // on the model's clock: no window
      gauges_ = std::make_unique<ObservationOperator>(fc.mesh(), fc.step().locator(), gauges->series,
                                                      base_.frame == "boat_fixed", base_.motion.x0_m);
      gauge_sigma_ = gauges->sigma_m;
      used_.insert(used_.end(), gauges_->num_observations(), 1);
    }
  }
  int m_waves() const { return op_->num_observations(); }
  int m_track() const { return static_cast<int>(track_rows_.size()); }
  int m_gauges() const { return gauges_ ? gauges_->num_observations() : 0; }
  int gauges_begin() const { return m_waves() + m_track(); }
  int m() const { return m_waves() + m_track() + m_gauges(); }
  int n() const { return static_cast<int>(params_.size()); }

  CaseConfig ConfigAt(const Eigen::VectorXd& z) const {
    CaseConfig c = base_;
    for (int i = 0; i < n(); ++i) c = WithCalibrationParameter(c, params_[i].name, scale_[i] * z[i]);
    return c;
  }
  double Nuisance(const Eigen::VectorXd& z, const char* name) const {
    for (int i = 0; i < n(); ++i)
      if (params_[i].name == name) return scale_[i] * z[i];
    return 0.0;
  }

  // Residuals (and the Jacobian, d r / d z) at z; false when a run fails.
  bool Evaluate(const Eigen::VectorXd& z, bool jacobian) {
    // The trust region comes back to its last accepted point after a
    // rejected candidate: keep the point before the current one too.
    if (has_point_ && z != cur_.z && has_kept_ && z == kept_.z && (!jacobian || kept_.has_jacobian)) {
      std::swap(cur_, kept_);
      observed_ = false;  // the operators hold the other point's run
      return true;
    }
    const bool same = has_point_ && z == cur_.z;
    if (same && (!jacobian || cur_.has_jacobian)) return true;
    // A point a killed run had finished, from the store.
    if (!same && store_) {
      Point stored;
      if (const std::optional<std::string> bytes = store_->Load(z);
          bytes && DecodePoint(*bytes, &stored) && stored.z == z && (!jacobian || stored.has_jacobian)) {
        if (has_point_) {
          kept_ = std::move(cur_);
          has_kept_ = true;
        }
        cur_ = std::move(stored);
        has_point_ = true;
        observed_ = false;
        return true;
      }
    }
    const CaseConfig config = ConfigAt(z);
    const double tau = Nuisance(z, "data.time_offset_s"), delta = Nuisance(z, "data.datum_offset_m");
    op_->set_time_offset_s(tau);
    if (track_) track_->set_time_offset_s(tau);
    ScullModel model(config);
    // The forward run: for a new point, and again for the current one when
    // the operators no longer hold its run (their tangents take the cells
    // the run chose); the second gives the same values bit for bit.
    if (!same || !observed_) {
      if (!same && has_point_) {
        kept_ = cur_;
        has_kept_ = true;
      }
      const auto t0 = std::chrono::steady_clock::now();
      const ScullRunSummary sum = ObserveScullRun(model, op_.get(), track_.get(), gauges_.get());
      forward_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++forward_runs;
      if (!sum.ok()) {
        message = "forward run failed: " + sum.message;
        return false;
      }
      Point p;
      p.z = z;
      p.residual.resize(m());
      p.modelled_waves = op_->values().array() + delta;
      p.wave_rate = op_->rate();
      for (int k = 0; k < m_waves(); ++k) {
        const double y = p.modelled_waves[k];
        if (std::isnan(y) && used_[k]) ++p.uncovered;
        p.residual[k] = std::isnan(y) || !used_[k] ? 0.0 : (y - op_->data_values()[k]) / sigma_;
      }
      if (track_) {
        p.modelled_track = track_->values();
        p.track_rate = track_->rate();
        for (int r = 0; r < m_track(); ++r) {
          const int k = track_rows_[r];
          const double y = p.modelled_track[k];
          const bool used = used_[m_waves() + r];
          if (std::isnan(y) && used) ++p.uncovered;
          p.residual[m_waves() + r] = std::isnan(y) || !used ? 0.0 : (y - track_->data_values()[k]) / track_sigma_[r];
        }
      }
      if (gauges_) {
        p.modelled_gauges = gauges_->values();
        for (int g = 0; g < m_gauges(); ++g) {
          const double y = p.modelled_gauges[g];
          if (std::isnan(y)) ++p.uncovered;
          p.residual[gauges_begin() + g] = std::isnan(y) ? 0.0 : (y - gauges_->data_values()[g]) / gauge_sigma_;
        }
      }
      cur_ = std::move(p);
      has_point_ = true;
      observed_ = true;
      if (store_) store_->Save(z, EncodePoint(cur_));
    }
    if (!jacobian) return true;
    Eigen::MatrixXd& J = cur_.jacobian;
    J.setZero(m(), n());
    const ScullState start = model.InitialState();
    const adjoint::Objective objective = adjoint::Objective::Parse("mean_speed_m_s");
    const adjoint::ScullStepLinearization shape(model);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(start.flow.eta_m.size());
    const Eigen::Vector3d zero3 = Eigen::Vector3d::Zero();
    for (int i = 0; i < n(); ++i) {
      const std::string& name = params_[i].name;
      const auto covered = [&](int row) { return Compared(row); };
      if (name == "data.datum_offset_m") {
        for (int k = 0; k < m_waves(); ++k) J(k, i) = covered(k) ? scale_[i] / sigma_ : 0.0;
        continue;
      }
      if (name == "data.time_offset_s") {
        for (int k = 0; k < m_waves(); ++k)
          J(k, i) = covered(k) && std::isfinite(cur_.wave_rate[k]) ? scale_[i] * cur_.wave_rate[k] / sigma_ : 0.0;
        for (int r = 0; r < m_track(); ++r) {
          const double rate = cur_.track_rate[track_rows_[r]];
          J(m_waves() + r, i) = covered(m_waves() + r) && std::isfinite(rate) ? scale_[i] * rate / track_sigma_[r] : 0.0;
        }
        continue;
      }
      adjoint::ScullParameterVector dp;
      if (name == "flow.chezy_m05_s") dp.chezy_m05_s = scale_[i];
      if (name == "drag.friction_scale") dp.ittc_a = scale_[i] / (1.0 + config.scull->drag.form_factor_k);
      if (name == "drag.ittc_b") dp.ittc_b = scale_[i];
      op_->Begin();
      op_->AddLevel(start.time_s, start.flow.eta_m, start.q[0], &zero, 0.0);
      if (gauges_) {
        gauges_->Begin();
        gauges_->AddLevel(start.time_s, start.flow.eta_m, start.q[0], &zero, 0.0);
      }
      if (track_) {
        track_->Begin();
        track_->AddLevel(start.time_s, Eigen::Vector3d(start.q[0], start.q[1], start.q[2]), &zero3);
      }
      const auto t0 = std::chrono::steady_clock::now();
      const adjoint::SweepResult t = adjoint::TangentSweep(
          model, start, shape.Zero(), dp, objective,
          [&](int, const ScullState& after, const adjoint::ScullStateVector& d) {
            op_->AddLevel(after.time_s, after.flow.eta_m, after.q[0], &d.eta_m, d.q[0]);
            if (gauges_) gauges_->AddLevel(after.time_s, after.flow.eta_m, after.q[0], &d.eta_m, d.q[0]);
            if (track_) {
              const Eigen::Vector3d dq(d.q[0], d.q[1], d.q[2]);
              track_->AddLevel(after.time_s, Eigen::Vector3d(after.q[0], after.q[1], after.q[2]), &dq);
            }
          });
      ++tangent_sweeps;
      tangent_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!t.ok) {
        message = "tangent sweep failed: " + t.message;
        return false;
      }
      op_->Finish();
      for (int k = 0; k < m_waves(); ++k) {
        const double d = op_->tangent()[k];
        J(k, i) = std::isnan(d) || !covered(k) ? 0.0 : d / sigma_;
      }
      if (track_) {
        track_->Finish();
        for (int r = 0; r < m_track(); ++r) {
          const double d = track_->tangent()[track_rows_[r]];
          J(m_waves() + r, i) = std::isnan(d) || !covered(m_waves() + r) ? 0.0 : d / track_sigma_[r];
        }
      }
      if (gauges_) {
        gauges_->Finish();
        for (int g = 0; g < m_gauges(); ++g) {
          const double d = gauges_->tangent()[g];
          J(gauges_begin() + g, i) = std::isnan(d) || !covered(gauges_begin() + g) ? 0.0 : d / gauge_sigma_;
        }
      }
    }
    cur_.has_jacobian = true;
    if (store_) store_->Save(z, EncodePoint(cur_));
    return true;
  }
  // Points are kept in and answered from `store` (not owned; null: none).
  void set_store(PointStore* store) { store_ = store; }
  const Eigen::VectorXd& residual() const { return cur_.residual; }
  // Each residual row's weight 1/sigma.
  Eigen::VectorXd RowWeights() const {
    Eigen::VectorXd w(m());
    w.head(m_waves()).setConstant(1.0 / sigma_);
    for (int r = 0; r < m_track(); ++r) w[m_waves() + r] = 1.0 / track_sigma_[r];
    w.tail(m_gauges()).setConstant(1.0 / gauge_sigma_);
    return w;
  }
  // Whether residual row `row` compares the model with a datum at the
  // current point (inside the time window, covered by the run).
  bool Compared(int row) const {
    if (!used_[row]) return false;
    if (row < m_waves()) return std::isfinite(cur_.modelled_waves[row]);
    if (row >= gauges_begin()) return std::isfinite(cur_.modelled_gauges[row - gauges_begin()]);
    return std::isfinite(cur_.modelled_track[track_rows_[row - m_waves()]]);
  }
  const Eigen::MatrixXd& jacobian() const { return cur_.jacobian; }
  int uncovered() const { return cur_.uncovered; }
  const Eigen::VectorXd& modelled_waves() const { return cur_.modelled_waves; }
  const Eigen::VectorXd& modelled_track() const { return cur_.modelled_track; }
  const Eigen::VectorXd& modelled_gauges() const { return cur_.modelled_gauges; }
  const ObservationOperator* gauges() const { return gauges_.get(); }
  const ObservationOperator& op() const { return *op_; }

  int forward_runs = 0, tangent_sweeps = 0;
  int outside_window = 0;  // observations outside the run at some offset: not used
  double forward_time_s = 0.0, tangent_time_s = 0.0;
  std::string message;

 private:
  // What one point gives: the residuals, the model at the observations
  // (the frames with the datum offset), their time rates, the Jacobian.
  struct Point {
    Eigen::VectorXd z, residual, modelled_waves, wave_rate, modelled_track, track_rate, modelled_gauges;
    Eigen::MatrixXd jacobian;
    bool has_jacobian = false;
    int uncovered = 0;
  };
  const CaseConfig& base_;
  const WaveFrames& data_;
  const std::vector<CalibrationParameter>& params_;
  Eigen::VectorXd scale_;
  double sigma_;
  // The model whose mesh and point locator the observation operators keep
  // references to: owned here so that it outlives them (the calibration's
  // runs build their own models on the same mesh).
  std::unique_ptr<ScullModel> geometry_;
  std::unique_ptr<ObservationOperator> op_;
  std::unique_ptr<TrackObservation> track_;
  std::unique_ptr<ObservationOperator> gauges_;  // the wave gauges, if any
  double gauge_sigma_ = 1.0;
  std::vector<int> track_rows_;       // the used track observations
  std::vector<double> track_sigma_;   // their standard deviations
  std::vector<char> used_;            // per residual row: inside the run's window
  Point cur_, kept_;  // the current point and the one before
  bool has_point_ = false, has_kept_ = false;
  bool observed_ = false;  // the operators hold cur_'s forward run
  PointStore* store_ = nullptr;

  // A point's bytes in the store (everything but z, which names the file).
  static std::string EncodePoint(const Point& p) {
    std::string out;
    const auto pod = [&](const auto& v) { out.append(reinterpret_cast<const char*>(&v), sizeof v); };
    const auto vec = [&](const Eigen::VectorXd& v) {
      pod(static_cast<int64_t>(v.size()));
      if (v.size() > 0) out.append(reinterpret_cast<const char*>(v.data()), sizeof(double) * v.size());
    };
    vec(p.z);
    vec(p.residual);
    vec(p.modelled_waves);
    vec(p.wave_rate);
    vec(p.modelled_track);
    vec(p.track_rate);
    vec(p.modelled_gauges);
    pod(static_cast<int32_t>(p.has_jacobian));
    pod(static_cast<int32_t>(p.uncovered));
    pod(static_cast<int64_t>(p.jacobian.rows()));
    pod(static_cast<int64_t>(p.jacobian.cols()));
    if (p.jacobian.size() > 0)
      out.append(reinterpret_cast<const char*>(p.jacobian.data()), sizeof(double) * p.jacobian.size());
    return out;
  }
  // False when `bytes` is not a point of this evaluator's shape.
  bool DecodePoint(const std::string& bytes, Point* p) const {
    size_t at = 0;
    const auto take = [&](void* dst, size_t n) {
      if (n > bytes.size() - at) return false;
      if (n > 0) std::memcpy(dst, bytes.data() + at, n);
      at += n;
      return true;
    };
    const auto vec = [&](Eigen::VectorXd* v) {
      int64_t n = 0;
      if (!take(&n, sizeof n) || n < 0 || static_cast<uint64_t>(n) > (bytes.size() - at) / sizeof(double))
        return false;
      v->resize(n);
      return take(v->data(), sizeof(double) * n);
    };
    int32_t has_jacobian = 0, uncovered = 0;
    int64_t rows = 0, cols = 0;
    if (!vec(&p->z) || !vec(&p->residual) || !vec(&p->modelled_waves) || !vec(&p->wave_rate) ||
        !vec(&p->modelled_track) || !vec(&p->track_rate) || !vec(&p->modelled_gauges) ||
        !take(&has_jacobian, sizeof has_jacobian) || !take(&uncovered, sizeof uncovered) ||
        !take(&rows, sizeof rows) || !take(&cols, sizeof cols))
      return false;
    if (p->residual.size() != m() || p->z.size() != n() || p->modelled_waves.size() != m_waves()) return false;
    if (has_jacobian ? (rows != m() || cols != n()) : (rows != 0 || cols != 0)) return false;
    p->jacobian.resize(rows, cols);
    if (!take(p->jacobian.data(), sizeof(double) * rows * cols) || at != bytes.size()) return false;
    p->has_jacobian = has_jacobian != 0;
    p->uncovered = uncovered;
    return true;
  }
};

// Rows [begin, begin + count) of the evaluator's residuals as one residual
// block: the whole problem without a robust loss, one pixel with one (the
// loss then acts per pixel), the track as one block.
class RowsCost : public ceres::CostFunction {
 public:
  RowsCost(Evaluator* e, int begin, int count) : e_(e), begin_(begin), count_(count) {
    set_num_residuals(count);
    mutable_parameter_block_sizes()->push_back(e->n());
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(parameters[0], e_->n());
    const bool want = jacobians != nullptr && jacobians[0] != nullptr;
    if (!e_->Evaluate(z, want)) return false;
    Eigen::Map<Eigen::VectorXd>(residuals, count_) = e_->residual().segment(begin_, count_);
    if (want)
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[0], count_,
                                                                                          e_->n()) =
          e_->jacobian().middleRows(begin_, count_);
    return true;
  }

 private:
  Evaluator* e_;
  int begin_, count_;
};

class Progress : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    fmt::print("  iteration {:3d}  cost {:.6e}  |gradient| {:.3e}  |step| {:.3e}  {:.1f} s  {}\n", s.iteration,
               s.cost, s.gradient_max_norm, s.step_norm, s.cumulative_time_in_seconds, io::MemoryUseText());
    return ceres::SOLVER_CONTINUE;
  }
};

}  // namespace

CalibrationResult CalibrateWaves(const CaseConfig& base, const WaveFrames& data,
                                 const std::vector<CalibrationParameter>& parameters,
                                 const CalibrationOptions& options, const TrackData* track,
                                 const GaugeData* gauges) {
  const auto wall0 = std::chrono::steady_clock::now();
  CalibrationResult res;
  std::string error;
  if (!options.IsValid(&error) || (track && !track->IsValid(&error)) || (gauges && !gauges->IsValid(&error))) {
    res.message = error;
    return res;
  }
  const int n = static_cast<int>(parameters.size());
  if (n == 0) {
    res.message = "calibration: no parameters";
    return res;
  }
  Eigen::VectorXd scale(n), z(n);
  if (!base.scull || base.scull->fixed_strokes <= 0) {
    res.message = fmt::format(
        "calibration: run.fixed_strokes = {}: the calibration's runs must have a fixed length (set run.fixed_strokes "
        "> 0), or the samples they cover would change with the parameters",
        base.scull ? base.scull->fixed_strokes : 0);
    return res;
  }
  try {
    for (int i = 0; i < n; ++i) {
      const CalibrationParameter& p = parameters[i];
      CalibrationParameterValue(base, p.name);
      if (!(p.lower < p.upper) || !(p.initial >= p.lower && p.initial <= p.upper))
        throw std::invalid_argument(fmt::format("calibration parameter {}: initial {} must lie in [lower {}, upper {}]",
                                                p.name, p.initial, p.lower, p.upper));
      for (int k = 0; k < i; ++k)
        if (parameters[k].name == p.name)
          throw std::invalid_argument(fmt::format("calibration parameter {} is listed twice", p.name));
      // The unit of z: the start's magnitude, or for a start at 0 (the
      // offsets) the larger bound's.
      scale[i] = p.initial != 0.0 ? std::abs(p.initial) : std::max(std::abs(p.lower), std::abs(p.upper));
      z[i] = p.initial / scale[i];
      res.names.push_back(p.name);
    }
  } catch (const std::invalid_argument& e) {
    res.message = e.what();
    return res;
  }
  const bool estimate_sigma = options.sigma_m == 0.0 && !(data.standard_deviation_m > 0);
  const double sigma = options.sigma_m > 0 ? options.sigma_m : (data.standard_deviation_m > 0 ? data.standard_deviation_m : 1.0);
  Evaluator eval(base, data, parameters, scale, sigma, track, gauges);
  std::unique_ptr<PointStore> store;
  if (!options.point_store_dir.empty()) {
    store = std::make_unique<PointStore>(options.point_store_dir, options.point_store_key);
    eval.set_store(store.get());
  }
  res.observations = eval.m();
  res.wave_observations = eval.m_waves();
  res.track_observations = eval.m_track();
  res.gauge_observations = eval.m_gauges();
  if (eval.m_waves() == 0) {
    res.message = "calibration: the wave data have no valid pixel";
    return res;
  }

  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  if (options.loss == "none") {
    problem.AddResidualBlock(new RowsCost(&eval, 0, eval.m_waves()), nullptr, z.data());
  } else {
    for (int k = 0; k < eval.m_waves(); ++k) {
      ceres::LossFunction* loss = nullptr;
      if (options.loss == "huber") loss = new ceres::HuberLoss(options.loss_scale);
      if (options.loss == "cauchy") loss = new ceres::CauchyLoss(options.loss_scale);
      problem.AddResidualBlock(new RowsCost(&eval, k, 1), loss, z.data());
    }
  }
  if (eval.m_track() > 0) problem.AddResidualBlock(new RowsCost(&eval, eval.m_waves(), eval.m_track()), nullptr, z.data());
  if (eval.m_gauges() > 0)
    problem.AddResidualBlock(new RowsCost(&eval, eval.gauges_begin(), eval.m_gauges()), nullptr, z.data());
  for (int i = 0; i < n; ++i) {
    problem.SetParameterLowerBound(z.data(), i, parameters[i].lower / scale[i]);
    problem.SetParameterUpperBound(z.data(), i, parameters[i].upper / scale[i]);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.gradient_tolerance = options.gradient_tolerance;
  so.parameter_tolerance = options.parameter_tolerance;
  so.num_threads = 1;
  // With bounds, Ceres refines every trust-region step by a projected
  // Armijo line search, whose trial points cost a forward run each (and,
  // with its default cubic interpolation, a tangent sweep per parameter).
  // The step stays feasible without it (Ceres projects x + delta onto the
  // box), and the trust region itself controls the step: measured on the
  // shallow twin (experiments/calibration_twin.toml, Chezy at its bound),
  // 117 forward runs in 15 iterations with the search, 16 without, to the
  // same estimates.
  so.max_num_line_search_step_size_iterations = 0;
  Progress progress;
  if (options.progress) so.callbacks.push_back(&progress);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  res.message = summary.BriefReport();
  res.termination = ceres::TerminationTypeToString(summary.termination_type);
  res.initial_cost = summary.initial_cost;
  res.final_cost = summary.final_cost;
  res.iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable()) {
    res.message = "calibration: " + summary.message + (eval.message.empty() ? "" : " (" + eval.message + ")");
    res.forward_runs = eval.forward_runs;
    res.tangent_sweeps = eval.tangent_sweeps;
    return res;
  }
  res.estimate = scale.cwiseProduct(z);
  // The weighted Jacobian at the estimate, its spectrum and the covariance.
  if (!eval.Evaluate(z, true)) {
    res.message = "calibration: " + eval.message;
    return res;
  }
  res.uncovered_observations = eval.uncovered();
  res.observations_outside_window = eval.outside_window;
  res.jacobian_per_unit = eval.jacobian() * scale.cwiseInverse().asDiagonal();
  res.row_weight = eval.RowWeights();
  // Estimated from the waves' residuals alone (the track has its own).
  const double dof = std::max(1, eval.m_waves() - eval.uncovered() - n);
  res.sigma_m = estimate_sigma ? std::sqrt(eval.residual().head(eval.m_waves()).squaredNorm() / dof) : sigma;
  const double s2 = estimate_sigma ? res.sigma_m * res.sigma_m : 1.0;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(eval.jacobian(), Eigen::ComputeThinV);
  res.singular_values = svd.singularValues();
  res.singular_directions = svd.matrixV();
  const double smax = res.singular_values.size() ? res.singular_values[0] : 0.0;
  res.identified.assign(n, true);
  for (int j = 0; j < n; ++j)
    if (!(res.singular_values[j] > options.identifiability_threshold * smax))
      for (int i = 0; i < n; ++i)
        if (std::abs(res.singular_directions(i, j)) > std::sqrt(0.5) - 1e-12 || smax == 0.0) res.identified[i] = false;
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  co.min_reciprocal_condition_number = options.identifiability_threshold * options.identifiability_threshold;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{z.data(), z.data()}};
  Eigen::MatrixXd cz = Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  if (covariance.Compute(blocks, &problem)) {
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(n, n);
    covariance.GetCovarianceBlock(z.data(), z.data(), c.data());
    cz = c;
  }
  res.covariance = s2 * scale.asDiagonal() * cz * scale.asDiagonal();
  res.standard_deviation = res.covariance.diagonal().cwiseSqrt();
  res.correlation.resize(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      res.correlation(i, j) = res.covariance(i, j) / (res.standard_deviation[i] * res.standard_deviation[j]);
  // Not identified either: a direction the spectrum calls null, or a
  // standard deviation beyond the estimate itself (or none).
  for (int i = 0; i < n; ++i) {
    if (!(res.standard_deviation[i] < std::abs(res.estimate[i]))) res.identified[i] = false;
    if (!res.identified[i]) res.standard_deviation[i] = std::numeric_limits<double>::quiet_NaN();
  }
  res.forward_runs = eval.forward_runs;
  res.tangent_sweeps = eval.tangent_sweeps;
  if (store) {
    res.points_from_store = store->loaded();
    res.points_rejected_from_store = store->rejected();
  }
  for (const ceres::IterationSummary& it : summary.iterations)
    res.history.push_back({it.iteration, it.cost, it.gradient_max_norm, it.step_norm, it.cumulative_time_in_seconds});
  res.modelled_frames = data;
  std::fill(res.modelled_frames.eta_m.begin(), res.modelled_frames.eta_m.end(),
            std::numeric_limits<double>::quiet_NaN());
  const size_t nxy = data.nx() * data.ny();
  for (int k = 0; k < eval.m_waves(); ++k) {
    const auto& ij = eval.op().pixel_index()[k];
    res.modelled_frames.eta_m[eval.op().frame_of(k) * nxy + ij[1] * data.nx() + ij[0]] = eval.modelled_waves()[k];
  }
  res.modelled_frames.standard_deviation_m = 0.0;
  if (track) {
    res.modelled_track.time_s = track->track.time_s;
    const Eigen::VectorXd& q = eval.modelled_track();
    for (size_t k = 0; k < track->track.size(); ++k) {
      res.modelled_track.surge_m.push_back(q[3 * k]);
      res.modelled_track.heave_m.push_back(q[3 * k + 1]);
      res.modelled_track.pitch_rad.push_back(q[3 * k + 2]);
    }
  }
  if (gauges) {
    res.modelled_gauges = gauges->series;
    std::fill(res.modelled_gauges.eta_m.begin(), res.modelled_gauges.eta_m.end(),
              std::numeric_limits<double>::quiet_NaN());
    const ObservationOperator& g = *eval.gauges();
    for (int k = 0; k < eval.m_gauges(); ++k)
      res.modelled_gauges.eta_m[g.frame_of(k) * gauges->series.ng() + g.pixel_index()[k][0]] = eval.modelled_gauges()[k];
  }
  if (eval.forward_runs > 0 && res.iterations > 0) {
    const double unit = eval.forward_time_s / eval.forward_runs;
    res.tangent_sweep_forward_units = eval.tangent_time_s / std::max(1, eval.tangent_sweeps) / unit;
    res.forward_units_per_iteration = (eval.forward_time_s + eval.tangent_time_s) / unit / res.iterations;
  }
  res.ok = true;
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

ModelMisfit MisfitAt(const CaseConfig& base, const WaveFrames& data,
                     const std::vector<CalibrationParameter>& parameters, const Eigen::VectorXd& values,
                     const TrackData* track, const GaugeData* gauges) {
  ModelMisfit out;
  // Each parameter fixed at its value (the time window at that offset),
  // unit scale and unit deviations: the residuals are the misfits in m, rad.
  std::vector<CalibrationParameter> at;
  for (size_t i = 0; i < parameters.size(); ++i) at.push_back({parameters[i].name, values[i], values[i], values[i]});
  TrackData unit_track;
  if (track) {
    unit_track.track = track->track;
    unit_track.sigma_surge_m = track->sigma_surge_m > 0 ? 1.0 : 0.0;
    unit_track.sigma_heave_m = track->sigma_heave_m > 0 ? 1.0 : 0.0;
    unit_track.sigma_pitch_rad = track->sigma_pitch_rad > 0 ? 1.0 : 0.0;
  }
  GaugeData unit_gauges;
  if (gauges) unit_gauges = {gauges->series, 1.0};
  try {
    Evaluator e(base, data, at, Eigen::VectorXd::Ones(values.size()), 1.0, track ? &unit_track : nullptr,
                gauges ? &unit_gauges : nullptr);
    if (!e.Evaluate(values, false)) {
      out.message = e.message;
      return out;
    }
    const Eigen::VectorXd& r = e.residual();
    out.residual = Eigen::VectorXd::Constant(e.m(), std::numeric_limits<double>::quiet_NaN());
    for (int k = 0; k < e.m(); ++k)
      if (e.Compared(k)) out.residual[k] = r[k];
    double sum = 0, sum2 = 0;
    for (int k = 0; k < e.m_waves(); ++k)
      if (e.Compared(k)) {
        sum += r[k];
        sum2 += r[k] * r[k];
        ++out.waves;
      }
    out.waves_mean_m = out.waves ? sum / out.waves : 0.0;
    out.waves_rms_m = out.waves ? std::sqrt(sum2 / out.waves) : 0.0;
    // The used track components in their order (surge, heave, pitch).
    std::vector<int> component;
    if (track)
      for (int c = 0; c < 3; ++c)
        if ((c == 0 ? track->sigma_surge_m : c == 1 ? track->sigma_heave_m : track->sigma_pitch_rad) > 0)
          component.push_back(c);
    double c2[3] = {0, 0, 0};
    int cn[3] = {0, 0, 0};
    for (int k = e.m_waves(); k < e.gauges_begin(); ++k)
      if (e.Compared(k)) {
        const int c = component[(k - e.m_waves()) % component.size()];
        c2[c] += r[k] * r[k];
        ++cn[c];
      }
    out.track_samples = std::max({cn[0], cn[1], cn[2]});
    out.surge_rms_m = cn[0] ? std::sqrt(c2[0] / cn[0]) : 0.0;
    out.heave_rms_m = cn[1] ? std::sqrt(c2[1] / cn[1]) : 0.0;
    out.pitch_rms_rad = cn[2] ? std::sqrt(c2[2] / cn[2]) : 0.0;
  } catch (const std::exception& ex) {
    out.message = ex.what();
    return out;
  }
  out.ok = true;
  return out;
}

Eigen::VectorXd DiscretizationBias(const CaseConfig& base, const CaseConfig& refined, const WaveFrames& data,
                                   const std::vector<CalibrationParameter>& parameters,
                                   const CalibrationResult& result, const TrackData* track, const GaugeData* gauges,
                                   std::string* message) {
  const Eigen::Index n = static_cast<Eigen::Index>(parameters.size());
  Eigen::VectorXd bias = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
  const ModelMisfit coarse = MisfitAt(base, data, parameters, result.estimate, track, gauges);
  const ModelMisfit fine = MisfitAt(refined, data, parameters, result.estimate, track, gauges);
  if (!coarse.ok || !fine.ok) {
    *message = "discretization bias: " + (coarse.ok ? fine.message : coarse.message);
    return bias;
  }
  const Eigen::MatrixXd& J = result.jacobian_per_unit;
  if (coarse.residual.size() != J.rows() || fine.residual.size() != J.rows()) {
    *message = "discretization bias: the refined case gives other observations";
    return bias;
  }
  // e = y_model - y_refined, weighted, on the rows both compare.
  Eigen::VectorXd e = Eigen::VectorXd::Zero(J.rows());
  for (Eigen::Index k = 0; k < J.rows(); ++k)
    if (std::isfinite(coarse.residual[k]) && std::isfinite(fine.residual[k]))
      e[k] = (coarse.residual[k] - fine.residual[k]) * result.row_weight[k];
  // The directions the data do not determine carry no prediction.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinU | Eigen::ComputeThinV);
  svd.setThreshold(kIdentifiableRelativeSingularValue);
  bias = -svd.solve(e);
  for (Eigen::Index i = 0; i < n; ++i)
    if (!result.identified[i]) bias[i] = std::numeric_limits<double>::quiet_NaN();
  return bias;
}

}  // namespace rowflow::calibration
