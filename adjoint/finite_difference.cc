#include "adjoint/finite_difference.h"

#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>

namespace rowflow::adjoint {

bool FiniteDifferenceOptions::IsValid(std::string* error) const {
  if (!(relative_step > 0 && relative_step <= 0.1)) {
    *error = fmt::format("relative_step = {}: allowed (0, 0.1]", relative_step);
    return false;
  }
  if (fixed_strokes < 0) {
    *error = fmt::format("fixed_strokes = {}: allowed >= 0", fixed_strokes);
    return false;
  }
  if (threads < 1) {
    *error = fmt::format("threads = {}: allowed >= 1", threads);
    return false;
  }
  return true;
}

GradientResult FiniteDifferenceGradient(const ForwardModel& model, const Objective& objective,
                                        const std::vector<int>& parameters_in,
                                        const FiniteDifferenceOptions& options,
                                        const std::function<void(const std::string&)>& progress) {
  const auto start = std::chrono::steady_clock::now();
  GradientResult result;
  if (!options.IsValid(&result.message)) return result;
  const ParameterRegistry& reg = model.parameters();
  std::vector<int> parameters = parameters_in;
  if (parameters.empty())
    for (int i = 0; i < reg.size(); ++i) parameters.push_back(i);
  const ScullConfig& sc = *model.base().scull;
  result.fixed_strokes = options.fixed_strokes > 0 ? options.fixed_strokes
                         : sc.fixed_strokes > 0    ? sc.fixed_strokes
                                                   : sc.max_strokes;
  result.objective_unit = objective.unit();

  // Jobs: the base point, then (plus, minus) per parameter.
  const Eigen::VectorXd p0 = model.defaults();
  struct Job {
    Eigen::VectorXd p;
    int entry = -1;  // -1: the base point
    double value = 0.0;
    bool ok = false;
    std::string message;
  };
  std::vector<Job> jobs;
  jobs.push_back({p0, -1, 0.0, false, {}});
  for (size_t e = 0; e < parameters.size(); ++e) {
    const ParameterInfo& info = reg[parameters[e]];
    GradientEntry g;
    g.name = info.name;
    g.unit = info.unit;
    g.value = p0[parameters[e]];
    g.step = options.relative_step * (info.upper - info.lower);
    if (!(g.step > 0)) g.step = options.relative_step * std::max(std::abs(g.value), 1.0);
    const double hi = std::min(g.value + g.step, info.upper), lo = std::max(g.value - g.step, info.lower);
    g.one_sided = hi < g.value + g.step || lo > g.value - g.step;
    result.entries.push_back(g);
    Eigen::VectorXd plus = p0, minus = p0;
    plus[parameters[e]] = hi;
    minus[parameters[e]] = lo;
    jobs.push_back({plus, static_cast<int>(e), 0.0, false, {}});
    jobs.push_back({minus, static_cast<int>(e), 0.0, false, {}});
    if (options.richardson) {
      plus[parameters[e]] = std::min(g.value + 0.5 * g.step, info.upper);
      minus[parameters[e]] = std::max(g.value - 0.5 * g.step, info.lower);
      jobs.push_back({plus, static_cast<int>(e), 0.0, false, {}});
      jobs.push_back({minus, static_cast<int>(e), 0.0, false, {}});
    }
  }
  const size_t per_entry = options.richardson ? 4 : 2;

  std::atomic<size_t> next{1};
  std::mutex mutex;
  int done = 0;
  auto run_job = [&](size_t k) {
      Job& job = jobs[k];
      ForwardRunOptions run;
      run.fixed_strokes = result.fixed_strokes;
      run.start = options.start;
      run.start_com_velocity_m_s = options.start_com_velocity_m_s;
      // Whatever a run throws (memory, a library's error) fails this job
      // with its cause instead of ending the process from a worker thread.
      try {
        const ForwardEvaluation ev = model.Evaluate(job.p, run);
        job.ok = ev.ok;
        job.message = ev.message;
        if (ev.ok) job.value = objective.Evaluate(ev.outputs);
      } catch (const std::exception& e) {
        job.ok = false;
        job.message = e.what();
      }
      std::lock_guard<std::mutex> lock(mutex);
      ++done;
      if (progress)
        progress(fmt::format("  evaluation {}/{} ({}): {}", done, jobs.size(),
                             job.entry < 0 ? "base point" : result.entries[job.entry].name,
                             job.ok ? fmt::format("{} = {:.10g}", objective.text(), job.value)
                                    : "FAILED: " + job.message));
  };
  auto worker = [&] {
    for (size_t k = next++; k < jobs.size(); k = next++) run_job(k);
  };
  // The base point first: an objective naming no output, or a case that
  // fails as given, stops here.
  run_job(0);
  if (!jobs[0].ok) {
    result.objective_invalid = jobs[0].message.rfind("objective '", 0) == 0;
    result.message = "evaluation at the base point failed: " + jobs[0].message;
    result.evaluations = 1;
    return result;
  }
  std::vector<std::thread> pool;
  for (int t = 1; t < options.threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();

  result.evaluations = static_cast<int>(jobs.size());
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const Job& job : jobs)
    if (!job.ok) {
      result.message = fmt::format("evaluation at {} failed: {}",
                                   job.entry < 0 ? "the base point" : result.entries[job.entry].name,
                                   job.message);
      return result;
    }
  result.objective = jobs[0].value;
  for (size_t e = 0; e < result.entries.size(); ++e) {
    GradientEntry& g = result.entries[e];
    auto quotient = [&](size_t first) {
      const Job &plus = jobs[first], &minus = jobs[first + 1];
      return (plus.value - minus.value) / (plus.p[parameters[e]] - minus.p[parameters[e]]);
    };
    const double d_h = quotient(1 + per_entry * e);
    g.derivative = d_h;
    if (options.richardson) {
      const double d_half = quotient(3 + per_entry * e);
      g.richardson_change = std::abs(d_half - d_h);
      g.derivative = g.one_sided ? 2 * d_half - d_h : (4 * d_half - d_h) / 3;
    }
    g.elasticity = result.objective != 0 ? g.value / result.objective * g.derivative
                                         : std::numeric_limits<double>::quiet_NaN();
  }
  result.ok = true;
  return result;
}

}  // namespace rowflow::adjoint
