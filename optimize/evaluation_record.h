// The durable record of a study's evaluations and the cache in front of the
// model (the optimization studies'; reused by the calibration and the
// sensitivity batches).
//
// history.csv: a first line "# rowflow evaluation record v2 fingerprint=F"
// (F: the study's fingerprint, what decides whether a record belongs to a
// study), a header, and one line per finished evaluation, appended with a
// single write(2) and fsync(2) as the evaluation completes. Numbers are C99
// hexadecimal floating point ("%a": 0x1.8p+2), so a record read back is the
// same double bit for bit; Python reads them with float.fromhex. Columns:
//   eval, ok, gradient, forward_runs, adjoint_sweeps, tangent_sweeps,
//   wall_time_s, x:<variable>..., objective, c:<constraint i>...,
//   dJ/d:<variable>..., dc<i>/d:<variable>... (empty when gradient = 0),
//   message (quoted), checksum (XXH3-64 of the line before its last comma,
//   16 hex digits: a line whose checksum does not match is refused naming
//   the record and the line, as is a record of another format version).
// A run killed at any point (kill -9 included) leaves whole lines and at
// most one torn last line (no final newline); resuming drops the torn line,
// truncates the file there and appends after it.
//
// Resume is bit-exact: the drivers are deterministic, so a resumed run asks
// for the same points in the same order, and the cache answers the ones the
// record holds with the recorded values until the run goes past them.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_set>
#include <vector>

#include "optimize/problem.h"

namespace rowflow::optimize {

// FNV-1a 64 of `text`, as 16 hex digits: the study fingerprint's hash.
std::string Fingerprint(const std::string& text);

// One finished evaluation: the point and its values.
struct EvaluationEntry {
  int index = 0;  // 0-based, in the order evaluated
  Eigen::VectorXd x;
  PointValues values;
};

class EvaluationRecord {
 public:
  // Opens `path` for `problem` (its variables and constraints name the
  // columns). resume = false: `path` must not exist (std::invalid_argument
  // naming it otherwise, so no record is overwritten) and is created with
  // its header. resume = true: `path` must exist with this fingerprint and
  // header (std::invalid_argument naming the file and the mismatch
  // otherwise); its whole lines are read back, a torn last line dropped.
  // I/O failures throw std::runtime_error with the path and errno text.
  // An empty path: an in-memory record (no file, nothing durable).
  EvaluationRecord(const std::filesystem::path& path, const Problem& problem,
                   const std::string& fingerprint, bool resume);
  // Another process's record, read for its entries only: checked as for a
  // resume, a torn last line dropped but the file left as it is; Append
  // throws std::logic_error. The batch evaluator's view of the other ranks'
  // records (optimize/batch/record_set.h).
  static std::unique_ptr<EvaluationRecord> ReadOnly(const std::filesystem::path& path, const Problem& problem,
                                                    const std::string& fingerprint);
  ~EvaluationRecord();
  EvaluationRecord(const EvaluationRecord&) = delete;
  EvaluationRecord& operator=(const EvaluationRecord&) = delete;

  // The earliest entry at exactly x (bitwise equal) that has a gradient if
  // `gradient` (or failed); null when there is none. The earliest, so that
  // a resumed run, which sees the later entries too, is answered as the
  // original run was. The pointer stays valid for the
  // record's lifetime.
  const EvaluationEntry* Find(const Eigen::VectorXd& x, bool gradient) const;
  // Appends and makes durable (fsync) before returning; returns the entry.
  const EvaluationEntry& Append(const Eigen::VectorXd& x, const PointValues& values);

  int size() const;
  int resumed() const { return resumed_; }  // entries read back at opening
  bool dropped_torn_line() const { return dropped_torn_line_; }
  const std::filesystem::path& path() const { return path_; }
  // Entries in order (a copy of the pointers, under the lock).
  std::vector<const EvaluationEntry*> entries() const;

  // The header line's column names (without the comment line).
  static std::vector<std::string> ColumnNames(const Problem& problem);

  // One entry as a record line (with its newline) and back, bit for bit:
  // also how the batch evaluator sends results between processes. ParseLine
  // throws std::invalid_argument naming the record and `line_number`.
  std::string FormatLine(const EvaluationEntry& e) const;
  EvaluationEntry ParseLine(const std::string& line, int line_number) const;

 private:
  enum class Access { kWrite, kReadOnly };
  EvaluationRecord(const std::filesystem::path& path, const Problem& problem, const std::string& fingerprint,
                   bool resume, Access access);

  std::filesystem::path path_;
  int n_ = 0, m_ = 0;
  int fd_ = -1;
  int resumed_ = 0;
  bool dropped_torn_line_ = false;
  bool read_only_ = false;  // ReadOnly: entries read, nothing written
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<EvaluationEntry>> entries_;
  std::multimap<std::string, const EvaluationEntry*> by_point_;  // key: x's bytes
};

// What the drivers call: the problem behind the record. Each call at a
// point already evaluated (with a gradient if asked) is answered from the
// record; otherwise the problem is evaluated and the result appended.
// Counters separate new evaluations from answered ones.
class CachedEvaluator {
 public:
  // Neither is owned; both must outlive the evaluator (an in-memory
  // record, EvaluationRecord with an empty path, when nothing is durable).
  CachedEvaluator(const Problem& problem, EvaluationRecord& record);

  // The values at x (gradients if asked). A failed evaluation is recorded
  // and returned (ok = false); the drivers decide what to do with it.
  const PointValues& At(const Eigen::VectorXd& x, bool gradient);

  const Problem& problem() const { return problem_; }
  int new_evaluations() const { return new_evaluations_; }
  int answered_from_record() const { return answered_; }
  int forward_runs() const { return forward_runs_; }      // of all entries used, new or replayed
  int adjoint_sweeps() const { return adjoint_sweeps_; }
  int tangent_sweeps() const { return tangent_sweeps_; }
  int evaluations() const { return new_evaluations_ + replayed_; }  // distinct entries used
  // Called once per new or replayed entry (entry, replayed?).
  std::function<void(const EvaluationEntry&, bool replayed)> on_entry;
  // Entries handed out, in the order first used.
  const std::vector<const EvaluationEntry*>& used() const { return used_; }

 private:
  const Problem& problem_;
  EvaluationRecord& record_;
  std::vector<const EvaluationEntry*> used_;               // entries handed out, in order
  std::unordered_set<const EvaluationEntry*> used_set_;    // the same, for lookup
  int new_evaluations_ = 0, answered_ = 0, replayed_ = 0;
  int forward_runs_ = 0, adjoint_sweeps_ = 0, tangent_sweeps_ = 0;
};

}  // namespace rowflow::optimize
