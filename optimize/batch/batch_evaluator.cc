#include "optimize/batch/batch_evaluator.h"
#include "solver/io/memory_use.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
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
}

std::vector<PointValues> BatchEvaluator::Evaluate(const std::vector<Eigen::VectorXd>& points, bool gradient,
                                                  const std::string& phase, BatchSummary* summary) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  const int ranks = group_.size(), me = group_.rank();
  const int n = static_cast<int>(points.size());

  // Indices come from the group's dispenser as this rank's workers free up
  // (the main thread asks and, on rank 0, answers the other ranks); each
  // worker takes one, looks it up in the records, else evaluates it.
  const std::unique_ptr<WorkDispenser> dispenser = group_.Dispense(n);
  std::mutex mutex;
  std::condition_variable to_workers, to_main;
  std::deque<long> queue;
  bool no_more = false;
  int idle = 0, active = options_.threads, running = 0;
  int evaluated = 0, from_record = 0, failed = 0;
  std::vector<std::pair<long, EvaluationEntry>> mine;
  // The first exception a worker met outside an evaluation (the record
  // could not be written: a full disk, an I/O error): the batch stops and
  // the main thread rethrows it once every worker has returned.
  std::exception_ptr failure;
  auto work_loop = [&] {
    for (;;) {
      long i = 0;
      {
        std::unique_lock<std::mutex> lock(mutex);
        ++idle;
        to_main.notify_one();
        to_workers.wait(lock, [&] { return !queue.empty() || no_more; });
        --idle;
        if (queue.empty()) {
          --active;
          to_main.notify_one();
          return;
        }
        i = queue.front();
        queue.pop_front();
        ++running;
      }
      const Eigen::VectorXd& x = points[i];
      EvaluationEntry entry;
      bool recorded = false;
      if (const EvaluationEntry* e = records_.Find(x, gradient)) {
        entry = *e;
        recorded = true;
      } else {
        entry = records_.Append(x, optimize::EvaluateTimed(problem_, x, gradient));
      }
      std::lock_guard<std::mutex> lock(mutex);
      mine.emplace_back(i, std::move(entry));
      --running;
      ++(recorded ? from_record : evaluated);
      if (!mine.back().second.values.ok) ++failed;
      to_main.notify_one();
    }
  };
  auto work = [&] {
    try {
      work_loop();
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!failure) failure = std::current_exception();
      no_more = true;
      --active;
      to_workers.notify_all();
      to_main.notify_one();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < options_.threads; ++t) pool.emplace_back(work);
  {
    double next_line = options_.progress_interval_s;
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      // Asked rank 0 for an index, no answer yet (polled, not spun).
      bool awaiting = false;
      while (!no_more && idle > static_cast<int>(queue.size())) {
        long i = 0;
        lock.unlock();
        const WorkDispenser::Status status = dispenser->Next(&i);
        lock.lock();
        if (status == WorkDispenser::Status::kWait) {
          awaiting = true;
          break;
        }
        if (status == WorkDispenser::Status::kExhausted) {
          no_more = true;
          to_workers.notify_all();
        } else {
          queue.push_back(i);
          to_workers.notify_one();
        }
      }
      lock.unlock();
      dispenser->Serve();
      const bool finished = dispenser->Finished();
      lock.lock();
      if (no_more && active == 0 && (finished || failure)) break;
      // Woken by a worker that wants an index or is done (the predicate:
      // no wake-up is lost between the checks), else every millisecond to
      // serve the other ranks and poll for answers.
      to_main.wait_for(lock, std::chrono::milliseconds(1), [&] {
        return (!no_more && !awaiting && idle > static_cast<int>(queue.size())) || (no_more && active == 0);
      });
      if (me != 0 || options_.progress_interval_s <= 0.0 || elapsed() < next_line) continue;
      next_line = elapsed() + options_.progress_interval_s;
      const int d = evaluated + from_record;
      // Rank 0 sees its own work; the others' is taken to match it.
      const double share = static_cast<double>(n) / ranks;
      const double left = evaluated > 0 ? elapsed() / d * std::max(0.0, share - d) : 0.0;
      fmt::print("    {}: {} of {} points done{}{}, {} running, {} failed, {} left, {}\n", phase, d * ranks, n,
                 ranks > 1 ? fmt::format(" (rank 0's {} x {} ranks)", d, ranks) : std::string(),
                 from_record > 0 ? fmt::format(", {} from the record", from_record) : std::string(), running, failed,
                 evaluated > 0 ? fmt::format("~{:.0f} s", left) : std::string("?"), io::MemoryUseText());
      std::fflush(stdout);
    }
  }
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);

  // Every rank's results to every rank, as record lines: "<point> <line>".
  std::string lines = fmt::format("{} {}\n", evaluated, from_record);
  for (const auto& [i, entry] : mine) lines += fmt::format("{} ", i) + records_.own().FormatLine(entry);
  const std::vector<std::string> all = group_.AllGather(lines);
  std::vector<PointValues> values(n);
  std::vector<char> seen(n, 0);
  BatchSummary s;
  s.points = n;
  for (int r = 0; r < ranks; ++r) {
    std::istringstream in(all[r]);
    std::string line;
    std::getline(in, line);
    int rank_evaluated = 0, rank_recorded = 0;
    std::istringstream(line) >> rank_evaluated >> rank_recorded;
    s.evaluated += rank_evaluated;
    s.from_record += rank_recorded;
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
