#include "solver/model/forward_model.h"

#include <cmath>

#include "solver/model/start_momentum.h"

#include <algorithm>
#include <exception>
#include <optional>

namespace rowflow {

ForwardModel::ForwardModel(CaseConfig base) : base_(std::move(base)), registry_(base_) {}

CaseConfig ForwardModel::CaseAt(const Eigen::VectorXd& p) const {
  return registry_.Apply(base_, p);
}

ForwardEvaluation ForwardModel::Evaluate(const Eigen::VectorXd& p,
                                         const ForwardRunOptions& options) const {
  ForwardEvaluation ev;
  try {
    CaseConfig c = CaseAt(p);
    if (options.fixed_strokes > 0) {
      c.scull->fixed_strokes = options.fixed_strokes;
      c.scull->average_strokes = std::min(c.scull->average_strokes, options.fixed_strokes);
      if (!c.scull->crew.rowers.empty()) DeriveRowingTime(&c);
    }
    ScullModel model(c);
    // A stored state from another time step (the stroke rate or
    // run.steps_per_stroke changed): moved to this one at the same phase.
    std::optional<ScullState> retimed;
    if (options.start && options.start->dt_s > 0 && options.start->dt_s != model.dt_s()) {
      const double period_from = options.start_period_s > 0
                                     ? options.start_period_s
                                     : options.start->dt_s * c.scull->steps_per_stroke;
      retimed = RetimeScullState(*options.start, period_from, model.dt_s(), model.crew().period_s());
    }
    const ScullState* start = retimed ? &*retimed : options.start;
    std::optional<ScullState> kept;
    if (start && std::isfinite(options.start_com_velocity_m_s)) {
      kept = WithCentreOfMassSurgeVelocity(model, *start, options.start_com_velocity_m_s);
      start = &*kept;
    }
    ev.summary = RunScull(model, options.observer, options.final_state, start);
  } catch (const std::exception& e) {
    ev.message = e.what();
    return ev;
  }
  ev.ok = ev.summary.ok();
  ev.message = ev.summary.message;
  ev.outputs = ev.summary.outputs;
  if (!options.keep_records) ev.summary.records.clear();
  return ev;
}

}  // namespace rowflow
