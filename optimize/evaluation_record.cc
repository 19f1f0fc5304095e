#include "optimize/evaluation_record.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "solver/io/checksum.h"

namespace rowflow::optimize {

namespace {

[[noreturn]] void Fail(const std::filesystem::path& path, const std::string& what, int err) {
  throw std::runtime_error(
      fmt::format("evaluation record '{}': {}: {}", path.string(), what, std::strerror(err)));
}

// Writes all of `text` at the end of `fd` (O_APPEND), going on after a
// short write so that the error reported is the one that stopped it (a full
// disk's ENOSPC), not a stale errno. A killed or failed append leaves at
// most one torn last line, which resuming drops.
void WriteAll(int fd, const std::string& text, const std::filesystem::path& path, const char* what) {
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) Fail(path, what, n < 0 ? errno : EIO);
    done += static_cast<size_t>(n);
  }
}

std::string Hex(double v) { return fmt::format("{:a}", v); }

std::string Key(const Eigen::VectorXd& x) {
  return std::string(reinterpret_cast<const char*>(x.data()), sizeof(double) * x.size());
}

std::string Quote(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += "\"\"";
    else if (c == '\n' || c == '\r') q += ' ';
    else q += c;
  }
  return q + "\"";
}

// Splits one CSV line (fields separated by commas, the last may be quoted).
std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::string cur;
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') cur += '"', ++i;
      else if (c == '"') quoted = false;
      else cur += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  fields.push_back(cur);
  return fields;
}

// The record's format version: v2 ends every line with its checksum.
constexpr int kRecordVersion = 2;
constexpr char kFirstLinePrefix[] = "# rowflow evaluation record v";

std::string FirstLine(const std::string& fingerprint) {
  return fmt::format("{}{} fingerprint={}", kFirstLinePrefix, kRecordVersion, fingerprint);
}

// A record line's fields and their checksum: "<fields>,<16 hex digits>",
// the digits XXH3-64 of <fields> (io/checksum.h).
constexpr size_t kChecksumDigits = 16;

}  // namespace

std::string Fingerprint(const std::string& text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return fmt::format("{:016x}", h);
}

std::vector<std::string> EvaluationRecord::ColumnNames(const Problem& problem) {
  std::vector<std::string> c = {"eval",           "ok",           "gradient",
                                "forward_runs",   "adjoint_sweeps", "tangent_sweeps",
                                "wall_time_s"};
  for (const auto& v : problem.variables()) c.push_back("x:" + v.name);
  c.push_back("objective");
  for (const auto& k : problem.constraints()) c.push_back("c:" + k.name);
  for (const auto& v : problem.variables()) c.push_back("dJ/d:" + v.name);
  for (int i = 0; i < problem.num_constraints(); ++i)
    for (const auto& v : problem.variables()) c.push_back(fmt::format("dc{}/d:{}", i, v.name));
  c.push_back("message");
  c.push_back("checksum");
  return c;
}

EvaluationRecord::EvaluationRecord(const std::filesystem::path& path, const Problem& problem,
                                   const std::string& fingerprint, bool resume)
    : EvaluationRecord(path, problem, fingerprint, resume, Access::kWrite) {}

std::unique_ptr<EvaluationRecord> EvaluationRecord::ReadOnly(const std::filesystem::path& path,
                                                             const Problem& problem,
                                                             const std::string& fingerprint) {
  if (path.empty()) throw std::invalid_argument("a read-only evaluation record needs a path");
  return std::unique_ptr<EvaluationRecord>(new EvaluationRecord(path, problem, fingerprint, true, Access::kReadOnly));
}

EvaluationRecord::EvaluationRecord(const std::filesystem::path& path, const Problem& problem,
                                   const std::string& fingerprint, bool resume, Access access)
    : path_(path), n_(problem.num_variables()), m_(problem.num_constraints()), read_only_(access == Access::kReadOnly) {
  if (path.empty()) return;
  std::string header;
  {
    const auto names = ColumnNames(problem);
    for (size_t i = 0; i < names.size(); ++i) {
      // Names are written as they are; a comma or quote would break the header.
      if (names[i].find_first_of(",\"\n") != std::string::npos)
        throw std::invalid_argument(fmt::format(
            "evaluation record '{}': column name '{}' contains a comma, quote or newline",
            path.string(), names[i]));
      header += (i ? "," : "") + names[i];
    }
  }
  const std::string first = FirstLine(fingerprint);
  const std::string head_text = first + "\n" + header + "\n";
  if (!resume) {
    if (std::filesystem::exists(path))
      throw std::invalid_argument(fmt::format(
          "evaluation record '{}' exists: resume it (--resume) or choose another output "
          "directory",
          path.string()));
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
    if (fd_ < 0) Fail(path, "create", errno);
    // A record whose header could not be written holds nothing: it is
    // removed, so that the same command can simply be run again.
    try {
      WriteAll(fd_, head_text, path, "write header");
      if (::fsync(fd_) != 0) Fail(path, "fsync", errno);
    } catch (...) {
      ::close(fd_);
      fd_ = -1;
      ::unlink(path.c_str());
      throw;
    }
    return;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw std::invalid_argument(
        fmt::format("evaluation record '{}' to resume does not exist", path.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  // Killed while writing its header: no entry can follow, so the record
  // starts again from its header (nothing is lost).
  if (text.size() < head_text.size() && head_text.compare(0, text.size(), text) == 0) {
    dropped_torn_line_ = !text.empty();
    if (read_only_) return;
    fd_ = ::open(path.c_str(), O_WRONLY | O_TRUNC | O_APPEND | O_CLOEXEC);
    if (fd_ < 0) Fail(path, "open to rewrite its torn header", errno);
    WriteAll(fd_, head_text, path, "write header");
    if (::fsync(fd_) != 0) Fail(path, "fsync", errno);
    return;
  }
  size_t pos = 0, good_end = 0;
  int line_number = 0;
  while (pos < text.size()) {
    const size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) {
      dropped_torn_line_ = true;  // killed mid-write: no final newline
      break;
    }
    const std::string line = text.substr(pos, nl - pos);
    ++line_number;
    if (line_number == 1) {
      const std::string ours = fmt::format("{}{} ", kFirstLinePrefix, kRecordVersion);
      if (line.rfind(kFirstLinePrefix, 0) != 0)
        throw std::invalid_argument(fmt::format(
            "evaluation record '{}' is not a rowflow evaluation record: first line '{}'", path.string(),
            line.substr(0, 80)));
      if (line.rfind(ours, 0) != 0)
        throw std::invalid_argument(fmt::format(
            "evaluation record '{}' is of another format version (first line '{}'; this rowflow reads and "
            "writes v{}): resume it with the rowflow that wrote it, or start in another output directory",
            path.string(), line.substr(0, 80), kRecordVersion));
      if (line != first)
        throw std::invalid_argument(fmt::format(
            "evaluation record '{}' belongs to another study or code version: first line '{}', "
            "expected '{}'",
            path.string(), line.substr(0, 120), first));
    } else if (line_number == 2) {
      if (line != header)
        throw std::invalid_argument(fmt::format(
            "evaluation record '{}': header differs from this study's columns", path.string()));
    } else {
      auto e = std::make_unique<EvaluationEntry>(ParseLine(line, line_number));
      by_point_.emplace(Key(e->x), e.get());
      entries_.push_back(std::move(e));
    }
    pos = nl + 1;
    good_end = pos;
  }
  if (line_number < 2)
    throw std::invalid_argument(
        fmt::format("evaluation record '{}' has no header", path.string()));
  resumed_ = static_cast<int>(entries_.size());
  if (read_only_) return;
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) Fail(path, "open for append", errno);
  if (dropped_torn_line_) {
    if (::ftruncate(fd_, static_cast<off_t>(good_end)) != 0) Fail(path, "truncate torn line", errno);
    if (::fsync(fd_) != 0) Fail(path, "fsync", errno);
  }
}

EvaluationRecord::~EvaluationRecord() {
  if (fd_ >= 0) ::close(fd_);
}

std::string EvaluationRecord::FormatLine(const EvaluationEntry& e) const {
  const PointValues& v = e.values;
  std::string s = fmt::format("{},{},{},{},{},{},{}", e.index, v.ok ? 1 : 0, v.has_gradient ? 1 : 0,
                              v.forward_runs, v.adjoint_sweeps, v.tangent_sweeps, Hex(v.wall_time_s));
  for (int j = 0; j < n_; ++j) s += "," + Hex(e.x[j]);
  s += "," + Hex(v.objective);
  for (int i = 0; i < m_; ++i) s += "," + (i < v.constraints.size() ? Hex(v.constraints[i]) : "");
  const bool g = v.has_gradient;
  for (int j = 0; j < n_; ++j) s += "," + (g ? Hex(v.objective_gradient[j]) : std::string());
  for (int i = 0; i < m_; ++i)
    for (int j = 0; j < n_; ++j) s += "," + (g ? Hex(v.constraint_jacobian(i, j)) : std::string());
  s += "," + Quote(v.message);
  return s + "," + io::ChecksumHex(s) + "\n";
}

EvaluationEntry EvaluationRecord::ParseLine(const std::string& checked_line, int line_number) const {
  auto bad = [&](const std::string& what) {
    return std::invalid_argument(
        fmt::format("evaluation record '{}' line {}: {}", path_.string(), line_number, what));
  };
  const size_t comma = checked_line.rfind(',');
  if (comma == std::string::npos || checked_line.size() - comma - 1 != kChecksumDigits)
    throw bad("no checksum at the end of the line (a record of another format, or a corrupt line)");
  const std::string line = checked_line.substr(0, comma);
  const std::string stored = checked_line.substr(comma + 1), actual = io::ChecksumHex(line);
  if (stored != actual)
    throw bad(fmt::format("corrupt: checksum {}, the line's contents give {}", stored, actual));
  const std::vector<std::string> f = SplitCsv(line);
  const size_t expected = 7 + 2 * n_ + 1 + m_ + m_ * n_ + 1;
  if (f.size() != expected)
    throw bad(fmt::format("{} fields, expected {}", f.size(), expected));
  auto num = [&](size_t k) {
    if (f[k].empty()) throw bad(fmt::format("field {} is empty", k + 1));
    char* end = nullptr;
    const double d = std::strtod(f[k].c_str(), &end);
    if (end != f[k].c_str() + f[k].size()) throw bad(fmt::format("field {} '{}' is not a number", k + 1, f[k]));
    return d;
  };
  // A count or a flag: a whole number in [0, upper].
  auto count = [&](size_t k, double upper) {
    const double d = num(k);
    if (!(d >= 0 && d <= upper && d == std::floor(d)))
      throw bad(fmt::format("field {} '{}' is not a whole number in [0, {}]", k + 1, f[k], upper));
    return static_cast<int>(d);
  };
  constexpr double kMaxCount = std::numeric_limits<int>::max();
  EvaluationEntry e;
  e.index = count(0, kMaxCount);
  PointValues& v = e.values;
  v.ok = count(1, 1) != 0;
  v.has_gradient = count(2, 1) != 0;
  v.forward_runs = count(3, kMaxCount);
  v.adjoint_sweeps = count(4, kMaxCount);
  v.tangent_sweeps = count(5, kMaxCount);
  v.wall_time_s = num(6);
  size_t k = 7;
  e.x.resize(n_);
  for (int j = 0; j < n_; ++j) e.x[j] = num(k++);
  v.objective = num(k++);
  v.constraints.resize(m_);
  for (int i = 0; i < m_; ++i) v.constraints[i] = f[k].empty() ? 0.0 : num(k), ++k;
  if (v.has_gradient) {
    v.objective_gradient.resize(n_);
    v.constraint_jacobian.resize(m_, n_);
    for (int j = 0; j < n_; ++j) v.objective_gradient[j] = num(k++);
    for (int i = 0; i < m_; ++i)
      for (int j = 0; j < n_; ++j) v.constraint_jacobian(i, j) = num(k++);
  } else {
    k += n_ + m_ * n_;
  }
  v.message = f[k];
  return e;
}

const EvaluationEntry* EvaluationRecord::Find(const Eigen::VectorXd& x, bool gradient) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const EvaluationEntry* found = nullptr;
  auto [lo, hi] = by_point_.equal_range(Key(x));
  for (auto it = lo; it != hi; ++it) {
    const EvaluationEntry* e = it->second;
    if ((!gradient || e->values.has_gradient || !e->values.ok) && (!found || e->index < found->index))
      found = e;
  }
  return found;
}

const EvaluationEntry& EvaluationRecord::Append(const Eigen::VectorXd& x, const PointValues& values) {
  if (read_only_)
    throw std::logic_error(fmt::format("evaluation record '{}' was opened read-only", path_.string()));
  std::lock_guard<std::mutex> lock(mutex_);
  auto e = std::make_unique<EvaluationEntry>();
  e->index = static_cast<int>(entries_.size());
  e->x = x;
  e->values = values;
  if (fd_ >= 0) {
    const std::string line = FormatLine(*e);
    WriteAll(fd_, line, path_, "append");
    if (::fsync(fd_) != 0) Fail(path_, "fsync", errno);
  }
  by_point_.emplace(Key(x), e.get());
  entries_.push_back(std::move(e));
  return *entries_.back();
}

int EvaluationRecord::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(entries_.size());
}

std::vector<const EvaluationEntry*> EvaluationRecord::entries() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<const EvaluationEntry*> out;
  for (const auto& e : entries_) out.push_back(e.get());
  return out;
}

CachedEvaluator::CachedEvaluator(const Problem& problem, EvaluationRecord& record)
    : problem_(problem), record_(record) {}

const PointValues& CachedEvaluator::At(const Eigen::VectorXd& x, bool gradient) {
  if (const EvaluationEntry* e = record_.Find(x, gradient)) {
    if (!used_set_.insert(e).second) {
      ++answered_;
      return e->values;
    }
    // An entry of the resumed part, used for the first time in this run.
    used_.push_back(e);
    ++replayed_;
    forward_runs_ += e->values.forward_runs;
    adjoint_sweeps_ += e->values.adjoint_sweeps;
    tangent_sweeps_ += e->values.tangent_sweeps;
    if (on_entry) on_entry(*e, true);
    return e->values;
  }
  const PointValues v = EvaluateTimed(problem_, x, gradient);
  const EvaluationEntry& e = record_.Append(x, v);
  used_.push_back(&e);
  used_set_.insert(&e);
  ++new_evaluations_;
  forward_runs_ += v.forward_runs;
  adjoint_sweeps_ += v.adjoint_sweeps;
  tangent_sweeps_ += v.tangent_sweeps;
  if (on_entry) on_entry(e, false);
  return e.values;
}

}  // namespace rowflow::optimize
