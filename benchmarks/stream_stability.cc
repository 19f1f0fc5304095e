// Growth per step of the flow step's tangent about the boat-fixed free
// stream (adjoint/stream_stability.h) on a case's own mesh, flow options and
// time step, with its hull removed: the check that a scheme does not grow
// in the stream a study runs in. The start fills the whole mesh, so a mode
// that grows anywhere (at an open boundary's corner, say) dominates the
// tail while the rest washes out.
//
// Run: build/benchmarks/stream_stability CASE.toml [--speed U] [--steps N]
//        [--semi-lagrangian S] [--explicit-flux F] [--passes P] [--theta T]
//      (the case's [motion] speed_m_s, or U; 300 steps by default)
#include <fmt/format.h>

#include <cstdlib>
#include <cstring>
#include <exception>

#include "adjoint/stream_stability.h"
#include "solver/model/case_config.h"

using namespace rowflow;

int main(int argc, char** argv) {
  std::string path, scheme, flux;
  double speed = -1.0, theta = -1.0;
  int passes = 0;
  adjoint::StreamStabilityOptions options;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--speed") && i + 1 < argc) speed = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--steps") && i + 1 < argc) options.steps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--semi-lagrangian") && i + 1 < argc) scheme = argv[++i];
    else if (!std::strcmp(argv[i], "--explicit-flux") && i + 1 < argc) flux = argv[++i];
    else if (!std::strcmp(argv[i], "--passes") && i + 1 < argc) passes = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--theta") && i + 1 < argc) theta = std::atof(argv[++i]);
    else path = argv[i];
  }
  if (path.empty()) {
    fmt::print(stderr, "usage: stream_stability CASE.toml [--speed U] [--steps N] [--semi-lagrangian S] "
                       "[--explicit-flux F] [--passes P] [--theta T]\n");
    return 2;
  }
  try {
    CaseConfig config = ReadCaseConfig(path);
    config.hull.enabled = false;
    if (speed >= 0) config.motion.speed_m_s = speed;
    if (!scheme.empty()) config.flow.semi_lagrangian = scheme;
    if (!flux.empty()) config.flow.explicit_flux_velocity = flux;
    if (passes > 0) config.flow.surface_iterations = passes;
    if (theta > 0) config.flow.theta = theta;
    std::string error;
    if (!config.flow.IsValid(&error)) {
      fmt::print(stderr, "stream_stability: {}\n", error);
      return 2;
    }
    options.tail_steps = std::min(options.tail_steps, options.steps);
    options.warmup_steps =
        static_cast<int>(std::ceil(config.motion.ramp_time_s / config.time.dt_s)) + 5;
    FlowCase fc(config);
    fmt::print("{}: {} cells, {} m/s, dt {} s, semi_lagrangian \"{}\", explicit flux \"{}\", theta {}, "
               "{} pass(es)\n",
               path, fc.mesh().num_cells(), config.motion.speed_m_s, config.time.dt_s,
               config.flow.semi_lagrangian, config.flow.explicit_flux_velocity, config.flow.theta,
               config.flow.surface_iterations);
    const adjoint::StreamStabilitySummary s =
        adjoint::MeasureStreamStability(fc, options, [&](int n, double ratio) {
          if (n % 50 == 0) fmt::print("  step {:4d}: |v_n| / |v_n-1| = {:.6f}\n", n, ratio);
        });
    if (!s.ok) {
      fmt::print(stderr, "stream_stability: {}\n", s.message);
      return 1;
    }
    fmt::print("stream Courant {:.3f}; growth per step over the last {} steps {:.9f} (largest single "
               "step {:.6f}); |v_{}| / |v_0| = {:.4g}\n",
               s.stream_courant, options.tail_steps, s.growth_per_step, s.max_step_growth, options.steps,
               s.norm_ratio.back());
    fmt::print("the last iterate peaks at ({:.2f}, {:.2f}) m (eta) and ({:.2f}, {:.2f}) m (u)\n",
               s.eta_peak_m.x(), s.eta_peak_m.y(), s.u_peak_m.x(), s.u_peak_m.y());
    return 0;
  } catch (const std::exception& e) {
    fmt::print(stderr, "stream_stability: {}\n", e.what());
    return 1;
  }
}
