#include "optimize/batch/batch_evaluator.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <sstream>
#include <thread>

namespace rowflow::batch {

using optimize::EvaluationEntry;
using optimize::PointValues;

bool BatchOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (threads < 1 || threads > 256) return fail(fmt::format("threads = {}: allowed 1 to 256", threads));
  if (!(progress_interval_s >= 0.0))
    return fail(fmt::format("progress_interval_s = {}: allowed >= 0", progress_interval_s));
  return true;
}

int DefaultThreads(const ProcessGroup& group) {
  const int hardware = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::max(1, hardware / std::max(1, group.local_size()));
}

BatchEvaluator::BatchEvaluator(const optimize::Problem& problem, const ProcessGroup& group, RecordSet& records,
                               BatchOptions options)
    : problem_(problem), group_(group), records_(records), options_(options) {
  std::string error;
  if (!options_.IsValid(&error)) throw std::invalid_argument("batch options: " + error);
  say = [](const std::string& line) {
    std::fputs((line + "\n").c_str(), stdout);
    std::fflush(stdout);
  };
}

std::vector<PointValues> BatchEvaluator::Evaluate(const std::vector<Eigen::VectorXd>& points, bool gradient,
                                                  const std::string& phase, BatchSummary* summary) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  const int ranks = group_.size(), me = group_.rank();
  const int n = static_cast<int>(points.size());

  // This rank's share, and which of it the records answer.
  std::vector<int> share;
  for (int i = me; i < n; i += ranks) share.push_back(i);
  std::vector<EvaluationEntry> entries(share.size());
  std::vector<size_t> pending;
  int from_record = 0;
  for (size_t k = 0; k < share.size(); ++k) {
    if (const EvaluationEntry* e = records_.Find(points[share[k]], gradient)) {
      entries[k] = *e;
      ++from_record;
    } else {
      pending.push_back(k);
    }
  }

  std::atomic<size_t> next{0};
  std::atomic<int> done{0}, running{0}, failed{0};
  std::mutex mutex;
  std::condition_variable finished;
  auto work = [&] {
    for (;;) {
      const size_t j = next++;
      if (j >= pending.size()) break;
      const size_t k = pending[j];
      const Eigen::VectorXd& x = points[share[k]];
      ++running;
      const auto start = std::chrono::steady_clock::now();
      PointValues v;
      try {
        v = problem_.Evaluate(x, gradient);
      } catch (const std::exception& e) {
        v = PointValues();
        v.message = std::string("evaluation threw: ") + e.what();
      }
      if (v.wall_time_s == 0.0)
        v.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (!v.ok) ++failed;
      entries[k] = records_.Append(x, v);
      --running;
      ++done;
      std::lock_guard<std::mutex> lock(mutex);
      finished.notify_all();
    }
  };
  const int threads = std::min<int>(options_.threads, std::max<size_t>(1, pending.size()));
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(work);
  {
    double next_line = options_.progress_interval_s;
    std::unique_lock<std::mutex> lock(mutex);
    while (done.load() < static_cast<int>(pending.size())) {
      finished.wait_for(lock, std::chrono::milliseconds(200));
      if (me != 0 || options_.progress_interval_s <= 0.0 || elapsed() < next_line) continue;
      next_line = elapsed() + options_.progress_interval_s;
      const int d = done.load();
      const double left = d > 0 ? elapsed() / d * (static_cast<double>(pending.size()) - d) : 0.0;
      say(fmt::format("    {}: {} of {} points{} done{}, {} running, {} failed, {} left", phase,
                      d + from_record, share.size(),
                      ranks > 1 ? fmt::format(" (rank 0's share of {} on {} ranks)", n, ranks) : std::string(),
                      from_record > 0 ? fmt::format(" ({} from the record)", from_record) : std::string(),
                      running.load(), failed.load(), d > 0 ? fmt::format("~{:.0f} s", left) : std::string("?")));
    }
  }
  for (std::thread& t : pool) t.join();

  // Every rank's results to every rank, as record lines: "<point> <line>".
  std::string mine = fmt::format("{} {}\n", static_cast<int>(pending.size()), from_record);
  for (size_t k = 0; k < share.size(); ++k) mine += fmt::format("{} ", share[k]) + records_.own().FormatLine(entries[k]);
  const std::vector<std::string> all = group_.AllGather(mine);
  std::vector<PointValues> values(n);
  std::vector<char> seen(n, 0);
  BatchSummary s;
  s.points = n;
  for (int r = 0; r < ranks; ++r) {
    std::istringstream in(all[r]);
    std::string line;
    std::getline(in, line);
    int evaluated = 0, recorded = 0;
    std::istringstream(line) >> evaluated >> recorded;
    s.evaluated += evaluated;
    s.from_record += recorded;
    int line_number = 1;
    while (std::getline(in, line)) {
      ++line_number;
      const size_t space = line.find(' ');
      const int i = std::stoi(line.substr(0, space));
      if (i < 0 || i >= n || seen[i])
        throw std::runtime_error(fmt::format("batch '{}': rank {} sent point {} of {} twice or out of range", phase,
                                             r, i, n));
      seen[i] = 1;
      values[i] = records_.own().ParseLine(line.substr(space + 1), line_number).values;
    }
  }
  for (int i = 0; i < n; ++i) {
    if (!seen[i]) throw std::runtime_error(fmt::format("batch '{}': no rank sent point {}", phase, i));
    const PointValues& v = values[i];
    if (!v.ok) ++s.failed;
    s.forward_runs += v.forward_runs;
    s.adjoint_sweeps += v.adjoint_sweeps;
    s.tangent_sweeps += v.tangent_sweeps;
  }
  s.wall_time_s = elapsed();
  if (summary) *summary = s;
  return values;
}

}  // namespace rowflow::batch
