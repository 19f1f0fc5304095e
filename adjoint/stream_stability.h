// Linear stability of the flow step about a steady boat-fixed stream: the
// growth per step of the step's tangent (adjoint/flow_step_linearization.h)
// by power iteration. In the boat-fixed frame, with no hull, the water runs
// past at -U once the frame's ramp is over; that free stream is an exact
// steady state of the step (the lake at rest carried by the frame), so the
// tangent about it is one fixed matrix J, and |J^n v| / |J^{n-1} v| tends
// to its spectral radius. A scheme that grows in a stream (semi-Lagrangian
// interpolants sharper than the smoothing P1, flow/semi_lagrangian.h) shows
// a radius above 1 here long before a run blows up.
//
// The norm is Euclidean over (u, H, eta, w), each scaled to a wave of the
// same energy: u by sqrt(h / g), H and eta by 1. In an open domain whatever
// the stream carries out is lost to the norm: start the iteration where it
// stays inside for all its steps (StreamStabilityOptions::seed_x_*), with
// walls along the stream so that the waves it makes stay too.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "solver/model/flow_case.h"

namespace rowflow::adjoint {

struct StreamStabilityOptions {
  // Primal steps before the iteration: past the frame's ramp, so that the
  // stream is steady (>= 0).
  int warmup_steps = 60;
  // Tangent steps of the power iteration (>= 2).
  int steps = 300;
  // The reported growth is the mean over the last tail_steps steps
  // (1 .. steps): the first ones carry the random start's transient.
  int tail_steps = 100;
  // Seed of the random start vector, and the band of x (m, frame
  // coordinates) it fills: elsewhere it starts at zero. A start upstream
  // that the stream cannot carry out of omega within `steps` measures the
  // scheme's growth; one that leaves through the outflow measures the
  // washout.
  unsigned seed = 1;
  double seed_x_min_m = -1e300, seed_x_max_m = 1e300;
  bool IsValid(std::string* error) const;
};

struct StreamStabilitySummary {
  bool ok = false;
  std::string message;  // why it stopped (a step failed, options invalid)
  // (|v_n| / |v_{n-tail}|)^(1/tail): growth per step over the tail.
  double growth_per_step = 0.0;
  // The largest single-step ratio |v_n| / |v_{n-1}| over the tail.
  double max_step_growth = 0.0;
  // |v_n| / |v_0| per step n = 0 .. steps.
  std::vector<double> norm_ratio;
  // Where the last iterate peaks: the centroid of its largest |eta| and
  // the midpoint of its largest scaled |u| (m, frame coordinates).
  Eigen::Vector2d eta_peak_m = Eigen::Vector2d::Zero(), u_peak_m = Eigen::Vector2d::Zero();
  // The stream's Courant number |U| dt / (shortest edge).
  double stream_courant = 0.0;
};

// fc must run the boat-fixed frame without a hull. progress (optional)
// receives (n, |v_n| / |v_{n-1}|) after each tangent step.
StreamStabilitySummary MeasureStreamStability(
    FlowCase& fc, const StreamStabilityOptions& options,
    const std::function<void(int, double)>& progress = {});

}  // namespace rowflow::adjoint
