// Cost of the semi-Lagrangian forms on one case, measured in the same run:
// wall time per triangle-step of the whole flow step (hull, constraint and,
// if the case has it, the correction step) with flow.semi_lagrangian =
// "smoothing" (the default) and "maccormack" with each explicit-flux
// velocity, at the case's own passes, mesh and time step. The forms run in
// turn, `--repeats` times each, and the fastest repeat counts, so that a
// busy machine biases none of them.
//
// Run: build/benchmarks/semi_lagrangian_cost CASE.toml [--steps N] [--repeats R]
//      (40 steps and 3 repeats by default; the case's hull and motion as given)
#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include "solver/model/case_config.h"
#include "solver/model/flow_case.h"
#include "solver/model/flow_run.h"

using namespace rowflow;

namespace {

struct Form {
  std::string semi_lagrangian, explicit_flux;
  double best_s = std::numeric_limits<double>::infinity();
  int steps = 0;
  bool failed = false;
};

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  int steps = 40, repeats = 3;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--steps") && i + 1 < argc) steps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--repeats") && i + 1 < argc) repeats = std::atoi(argv[++i]);
    else path = argv[i];
  }
  if (path.empty() || steps < 1 || repeats < 1) {
    fmt::print(stderr, "usage: semi_lagrangian_cost CASE.toml [--steps N >= 1] [--repeats R >= 1]\n");
    return 2;
  }
  try {
    const CaseConfig base = ReadCaseConfig(path);
    if (base.scull) {
      fmt::print(stderr, "semi_lagrangian_cost: {} is a scull case; give a towed or free-surface case\n",
                 path);
      return 2;
    }
    std::vector<Form> forms = {{"smoothing", "edge"}, {"maccormack", "edge"}, {"maccormack", "advected"}};
    int cells = 0;
    for (int r = 0; r < repeats; ++r) {
      for (Form& f : forms) {
        CaseConfig c = base;
        c.flow.semi_lagrangian = f.semi_lagrangian;
        c.flow.explicit_flux_velocity = f.explicit_flux;
        c.time.end_time_s = steps * c.time.dt_s;
        c.output = OutputConfig();
        FlowCase fc(c);
        cells = fc.mesh().num_cells();
        const FlowRunSummary s = RunFlowCase(fc, nullptr, nullptr);
        if (s.termination != FlowRunSummary::Termination::kCompleted) {
          f.failed = true;
          fmt::print("  {} / {}: {}\n", f.semi_lagrangian, f.explicit_flux, s.BriefReport());
          continue;
        }
        f.best_s = std::min(f.best_s, s.wall_time_s);
        f.steps = s.steps;
        fmt::print("  repeat {}: {:>10} / {:<8} {:.3f} s for {} steps\n", r + 1, f.semi_lagrangian,
                   f.explicit_flux, s.wall_time_s, s.steps);
      }
    }
    fmt::print("{}: {} triangles, {} steps of {} s, {} pass(es), pressure \"{}\", {} layer(s)\n", path,
               cells, steps, base.time.dt_s, base.flow.surface_iterations, base.flow.pressure,
               base.flow.num_layers);
    fmt::print("{:>10} {:>9} {:>22} {:>14}\n", "form", "flux", "us per triangle-step", "vs smoothing");
    const double reference = forms[0].best_s / std::max(1, forms[0].steps);
    for (const Form& f : forms) {
      if (f.failed) {
        fmt::print("{:>10} {:>9} {:>22}\n", f.semi_lagrangian, f.explicit_flux, "failed");
        continue;
      }
      const double per_step = f.best_s / f.steps;
      fmt::print("{:>10} {:>9} {:>22.3f} {:>+13.1f}%\n", f.semi_lagrangian, f.explicit_flux,
                 1e6 * per_step / cells, 100 * (per_step / reference - 1));
    }
    return 0;
  } catch (const std::exception& e) {
    fmt::print(stderr, "semi_lagrangian_cost: {}\n", e.what());
    return 1;
  }
}
