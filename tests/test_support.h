// Helpers for the system tests: build cases from TOML text, run the
// hydrostatic step directly on a state the test prepares.
#pragma once

#include <functional>
#include <string>

#include "solver/model/case_config.h"
#include "solver/model/flow_case.h"
#include "solver/model/flow_run.h"

namespace rowflow::testing {

inline CaseConfig CaseFromToml(const std::string& toml) {
  return ParseCaseConfig(toml, "test.toml");
}

// Advances `state` num_steps times with the case's prescribed hull and
// frame; calls `each` after every step. Returns false on a step failure.
inline bool Advance(FlowCase& fc, FlowState* state, int num_steps,
                    const std::function<void(const FlowState&, const StepDiagnostics&)>& each = {}) {
  HullSamples hull;
  StepDiagnostics diag;
  const double dt = fc.config().time.dt_s;
  for (int n = 0; n < num_steps; ++n) {
    const double t0 = state->time_s, t1 = t0 + dt;
    fc.SampleHullAt(t1, &hull);
    FrameMotion frame{fc.FrameVelocity(t0), fc.FrameVelocity(t1)};
    if (!fc.step().Advance(dt, fc.has_hull() ? &hull : nullptr, frame, state, &diag)) return false;
    if (each) each(*state, diag);
  }
  return true;
}

// Sets eta = head = level + f(x, y) at cell centroids (no hull under it).
inline void SetElevation(const FlowCase& fc, FlowState* s,
                         const std::function<double(double, double)>& f) {
  for (int i = 0; i < fc.mesh().num_cells(); ++i) {
    const auto c = fc.mesh().cell_centroid(i);
    s->eta_m[i] += f(c.x(), c.y());
    s->head_m[i] = s->eta_m[i];
  }
}

}  // namespace rowflow::testing
