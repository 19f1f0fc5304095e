#include "adjoint/stream_stability.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "adjoint/flow_step_linearization.h"

namespace rowflow::adjoint {

bool StreamStabilityOptions::IsValid(std::string* error) const {
  if (warmup_steps < 0) {
    *error = fmt::format("warmup_steps = {} must be >= 0", warmup_steps);
    return false;
  }
  if (!(seed_x_min_m < seed_x_max_m)) {
    *error = fmt::format("seed_x_min_m = {} must be below seed_x_max_m = {}", seed_x_min_m, seed_x_max_m);
    return false;
  }
  if (steps < 2) {
    *error = fmt::format("steps = {} must be >= 2", steps);
    return false;
  }
  if (tail_steps < 1 || tail_steps > steps) {
    *error = fmt::format("tail_steps = {} is out of range [1, {}] (steps)", tail_steps, steps);
    return false;
  }
  return true;
}

namespace {

// The energy-scaled Euclidean norm of a perturbation (stream_stability.h).
double Norm(const FlowStepOutputs& v, double u_scale) {
  double s = (u_scale * v.u_m_s).squaredNorm() + v.head_m.squaredNorm() + v.eta_m.squaredNorm();
  if (v.w_m_s.size()) s += (u_scale * v.w_m_s).squaredNorm();
  return std::sqrt(s);
}

// The random start: normal values in the seed band (u scaled by 1/u_scale,
// zero on walls), zero elsewhere; the head and eta alike (no hull).
void SeedPerturbation(const Mesh& mesh, const StreamStabilityOptions& options, double u_scale,
                      FlowStepOutputs* v) {
  std::mt19937 rng(options.seed);
  std::normal_distribution<double> normal;
  const auto in_band = [&](const Eigen::Vector2d& x) {
    return x.x() >= options.seed_x_min_m && x.x() <= options.seed_x_max_m;
  };
  for (int j = 0; j < mesh.num_edges(); ++j) {
    const bool wall = mesh.is_boundary_edge(j) && mesh.edge_boundary_kind(j) == BoundaryKind::kWall;
    for (int k = 0; k < v->u_m_s.rows(); ++k) {
      const double r = normal(rng);
      v->u_m_s(k, j) = !wall && in_band(mesh.edge_midpoint(j)) ? r / u_scale : 0.0;
    }
  }
  for (int i = 0; i < mesh.num_cells(); ++i) {
    const bool inside = in_band(mesh.cell_centroid(i));
    const double r = normal(rng);
    v->head_m[i] = inside ? r : 0.0;
    for (int k = 0; k < v->w_m_s.rows(); ++k) {
      const double rw = normal(rng);
      v->w_m_s(k, i) = inside ? rw / u_scale : 0.0;
    }
  }
  v->eta_m = v->head_m;
}

}  // namespace

StreamStabilitySummary MeasureStreamStability(FlowCase& fc, const StreamStabilityOptions& options,
                                              const std::function<void(int, double)>& progress) {
  StreamStabilitySummary summary;
  if (!options.IsValid(&summary.message)) return summary;
  if (!fc.boat_fixed() || fc.has_hull()) {
    summary.message = "the stream's stability needs frame = \"boat_fixed\" and [hull] enabled = false";
    return summary;
  }
  const FlowOptions& o = fc.step().options();
  const double dt = fc.config().time.dt_s, u_scale = std::sqrt(o.depth_m / o.gravity_m_s2);
  const Mesh& mesh = fc.mesh();
  double shortest = mesh.edge_length_m(0);
  for (int j = 1; j < mesh.num_edges(); ++j) shortest = std::min(shortest, mesh.edge_length_m(j));

  HullSamples none;
  FlowState state = fc.InitialState(&none);
  StepDiagnostics diag;
  const auto advance = [&](FlowStepTrace* trace, FlowState* before) {
    const double t0 = state.time_s, t1 = t0 + dt;
    const FrameMotion frame{fc.FrameVelocity(t0), fc.FrameVelocity(t1)};
    if (before) *before = state;
    if (!fc.step().Advance(dt, &none, frame, &state, &diag, &state.head_m, nullptr, trace)) {
      summary.message = fmt::format("the step from t = {:.4f} s failed: {}", t0, diag.message);
      return false;
    }
    return true;
  };
  for (int n = 0; n < options.warmup_steps; ++n)
    if (!advance(nullptr, nullptr)) return summary;
  summary.stream_courant = fc.FrameVelocity(state.time_s).norm() * dt / shortest;

  FlowStepLinearization lin(fc.step());
  FlowStepOutputs v = lin.ZeroOutputs();
  SeedPerturbation(mesh, options, u_scale, &v);
  if (v.u_m_s.norm() == 0.0) {
    summary.message = fmt::format("no edge lies in the seed band x in [{}, {}] m", options.seed_x_min_m,
                                  options.seed_x_max_m);
    return summary;
  }
  double norm = Norm(v, u_scale);
  const double norm0 = norm;
  summary.norm_ratio.push_back(1.0);
  FlowStepTrace trace;
  FlowState before;
  FlowStepInputs d = lin.ZeroInputs();
  for (int n = 1; n <= options.steps; ++n) {
    const double t0 = state.time_s;
    if (!advance(&trace, &before)) return summary;
    const FrameMotion frame{fc.FrameVelocity(t0), fc.FrameVelocity(t0 + dt)};
    const FlowLinearizationSummary ls = lin.Linearize(dt, before, &none, frame, trace);
    if (!ls.ok) {
      summary.message = "the step's linearization: " + ls.message;
      return summary;
    }
    d.u_m_s = v.u_m_s;
    d.head_m = v.head_m;
    d.eta_m = v.eta_m;
    if (v.w_m_s.size()) d.w_m_s = v.w_m_s;
    lin.Tangent(d, &v);
    const double next = Norm(v, u_scale), ratio = next / norm;
    if (!std::isfinite(next) || next == 0.0) {
      summary.message = fmt::format("the perturbation's norm became {} at step {}", next, n);
      return summary;
    }
    // Rescale to keep the iteration in range; the ratios carry the growth.
    summary.norm_ratio.push_back(summary.norm_ratio.back() * ratio);
    if (n > options.steps - options.tail_steps) summary.max_step_growth = std::max(summary.max_step_growth, ratio);
    const double scale = norm0 / next;
    v.u_m_s *= scale;
    v.head_m *= scale;
    v.eta_m *= scale;
    if (v.w_m_s.size()) v.w_m_s *= scale;
    norm = norm0;
    if (progress) progress(n, ratio);
  }
  Eigen::Index at = 0, layer = 0;
  v.eta_m.cwiseAbs().maxCoeff(&at);
  summary.eta_peak_m = mesh.cell_centroid(static_cast<int>(at));
  v.u_m_s.cwiseAbs().maxCoeff(&layer, &at);
  summary.u_peak_m = mesh.edge_midpoint(static_cast<int>(at));
  const int n = options.steps, m = options.tail_steps;
  summary.growth_per_step = std::pow(summary.norm_ratio[n] / summary.norm_ratio[n - m], 1.0 / m);
  summary.ok = true;
  return summary;
}

}  // namespace rowflow::adjoint
