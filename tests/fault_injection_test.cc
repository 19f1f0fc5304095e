// Faults injected into whole runs of the rowflow binary, as people meet them:
// a full disk (a tmpfs of a few pages as --out's file system), I/O errors on
// each kind of output (tests/faults/io_fault_shim.cc, preloaded), two
// processes given the same --out, an evaluation whose result is NaN, SIGKILL
// at a random point of a calibration and of a sensitivity batch on two MPI
// ranks, and cases too large for the memory available.
//
// Every faulted run must end with exit code 1 and its cause on standard
// error (never an abort), leave no temporary file, and close with a line
// that lists only files that exist. Resumed with the fault gone, the study
// must end at the unfaulted run's optimum bit for bit, evaluating only
// the points its record does not hold.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "tests/test_support.h"

#ifndef ROWFLOW_BINARY
#error "ROWFLOW_BINARY (path of the rowflow executable) must be defined by CMake"
#endif
#ifndef ROWFLOW_FAULT_SHIM
#error "ROWFLOW_FAULT_SHIM (path of the I/O fault library) must be defined by CMake"
#endif

namespace rowflow {
namespace {

namespace fs = std::filesystem;
using testing::CliRun;
using testing::ReadText;
using testing::ShellQuote;
using testing::WriteText;

// A surge-only quad (no flow field: each run takes a fraction of a second),
// two phase offsets optimized for mean speed by SLSQP.
std::string SurgeQuadCase() {
  return "name = \"surge_quad\"\n" + testing::QuadCrewTables("surge_only", 5.8) +
         "[run]\nsteps_per_stroke = 60\nmin_strokes = 2\nmax_strokes = 6\naverage_strokes = 1\n";
}

constexpr const char* kStudy = R"(name = "surge_quad_timing"
[problem]
case = "case.toml"
objective = "mean_speed_m_s"
sense = "maximize"
[run]
fixed_strokes = 2
average_strokes = 1
start = "periodic"
[[variables]]
name = "crew.rower_3.phase_offset"
lower = -0.05
upper = 0.05
[[variables]]
name = "crew.rower_2.phase_offset"
lower = -0.05
upper = 0.05
[algorithm]
name = "LD_SLSQP"
xtol_rel = 1e-6
max_evaluations = 5
[confirm]
enabled = false
)";

int WholeLines(const fs::path& p) {
  const std::string s = ReadText(p);
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

// Files below `dir` whose names mark them as temporaries of an atomic write
// (io/atomic_file.h: NAME.tmp.PID; the reports' NAME.tmp).
std::vector<std::string> Temporaries(const fs::path& dir) {
  std::vector<std::string> t;
  if (!fs::exists(dir)) return t;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.find(".tmp.") != std::string::npos || name.ends_with(".tmp")) t.push_back(e.path().string());
  }
  return t;
}

// The files a closing "wrote DIR/a, b and c[; not written: ...]" line
// names as written (empty when the run printed no such line).
std::vector<fs::path> FilesSaidWritten(const std::string& out) {
  std::vector<fs::path> files;
  size_t at = out.find("\nwrote ");
  if (at == std::string::npos) at = out.rfind("wrote ", 0) == 0 ? 0 : std::string::npos;
  else ++at;
  if (at == std::string::npos) return files;
  std::string list = out.substr(at + 6, out.find('\n', at) - at - 6);
  list = list.substr(0, list.find(';'));
  if (list.rfind("nothing", 0) == 0) return files;
  for (size_t p; (p = list.find(" and ")) != std::string::npos;) list.replace(p, 5, ", ");
  fs::path dir;
  size_t begin = 0;
  while (begin <= list.size()) {
    size_t end = list.find(", ", begin);
    if (end == std::string::npos) end = list.size();
    fs::path f = list.substr(begin, end - begin);
    if (dir.empty()) {
      dir = f.parent_path();
    } else {
      f = dir / f;
    }
    files.push_back(f);
    begin = end + 2;
  }
  return files;
}

class FaultInjection : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("rowflow_fault_injection_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    WriteText(dir_ / "case.toml", SurgeQuadCase());
    WriteText(dir_ / "study.toml", kStudy);
  }
  void TearDown() override {
    for (const fs::path& m : mounts_) std::system(("umount " + ShellQuote(m.string()) + " 2>/dev/null").c_str());
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // `rowflow args...` with `env` (NAME=VALUE words) before it.
  CliRun Run(const std::vector<std::string>& args, const std::vector<std::string>& env = {}) {
    std::vector<std::string> words = env;
    words.push_back(ROWFLOW_BINARY);
    words.insert(words.end(), args.begin(), args.end());
    return testing::RunCli("env", words, dir_, fmt::format("run{}", runs_++));
  }
  CliRun Optimize(const fs::path& out, bool resume, const std::vector<std::string>& env = {}) {
    std::vector<std::string> args = {"optimize", (dir_ / "study.toml").string(), "--out", out.string()};
    if (resume) args.push_back("--resume");
    return Run(args, env);
  }

  // The environment that makes the calls `op` on files whose path contains
  // `path` fail with `error` (EIO, ENOSPC) after `skip` of them succeed.
  static std::vector<std::string> EioEnv(const fs::path& path, const std::string& op, int skip = 0,
                                         int error = EIO) {
    return {"LD_PRELOAD=" + std::string(ROWFLOW_FAULT_SHIM), "ROWFLOW_FAULT_PATH=" + path.string(),
            "ROWFLOW_FAULT_OP=" + op, fmt::format("ROWFLOW_FAULT_SKIP={}", skip),
            fmt::format("ROWFLOW_FAULT_ERRNO={}", error),
            // The shim comes before the sanitizers' runtime in a sanitized build.
            std::string("ASAN_OPTIONS=verify_asan_link_order=0:") +
                (std::getenv("ASAN_OPTIONS") ? std::getenv("ASAN_OPTIONS") : "")};
  }

  // The unfaulted study: its result and best case, the reference.
  void Reference() {
    const CliRun r = Optimize(dir_ / "reference", false);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    reference_ = nlohmann::json::parse(ReadText(dir_ / "reference" / "result.json"));
    reference_best_ = ReadText(dir_ / "reference" / "best_case.toml");
  }

  // The checks every faulted run must pass; `cause`: text its error names.
  void ExpectCleanFailure(const CliRun& r, const fs::path& out, const std::string& cause, const std::string& what) {
    EXPECT_EQ(r.exit_code, 1) << what << ": " << r.err;
    EXPECT_NE(r.err.find(cause), std::string::npos) << what << ": " << r.err;
    EXPECT_EQ(r.err.find("terminate called"), std::string::npos) << what << ": " << r.err;
    EXPECT_TRUE(Temporaries(out).empty()) << what << ": " << fmt::format("{}", fmt::join(Temporaries(out), ", "));
    for (const fs::path& f : FilesSaidWritten(r.out)) EXPECT_TRUE(fs::exists(f)) << what << ": said written " << f;
  }

  // Resumes (or, when no record was begun, re-runs) the study in `out` with
  // the fault gone; it must reach the reference's optimum bit for bit and
  // evaluate only the points the record did not hold. Returns the number
  // of evaluations the record held.
  int ExpectResumedToReference(const fs::path& out, const std::string& what) {
    const fs::path history = out / "history.csv";
    const bool resume = fs::exists(history);
    const int recorded = resume ? std::max(0, WholeLines(history) - 2) : 0;
    const CliRun r = Optimize(out, resume);
    EXPECT_EQ(r.exit_code, 0) << what << ": " << r.err;
    if (r.exit_code != 0) return recorded;
    const nlohmann::json j = nlohmann::json::parse(ReadText(out / "result.json"));
    EXPECT_EQ(j["variables"].dump(), reference_["variables"].dump()) << what;
    EXPECT_EQ(j["objective"]["optimum"].get<double>(), reference_["objective"]["optimum"].get<double>()) << what;
    EXPECT_EQ(ReadText(out / "best_case.toml"), reference_best_) << what;
    const int distinct = j["evaluations"]["distinct_points"].get<int>();
    EXPECT_EQ(j["evaluations"]["new_in_this_run"].get<int>(), distinct - std::min(recorded, distinct)) << what;
    EXPECT_TRUE(Temporaries(out).empty()) << what;
    return recorded;
  }

  // A tmpfs of `pages` pages at `where` (created); false when this process
  // may not mount one (not root, or no mount namespace rights).
  bool MountSmallDisk(const fs::path& where, int pages) {
    fs::create_directories(where);
    const std::string cmd = fmt::format("mount -t tmpfs -o size={}k tmpfs {} 2>/dev/null", 4 * pages,
                                        ShellQuote(where.string()));
    if (std::system(cmd.c_str()) != 0) return false;
    mounts_.push_back(where);
    return true;
  }
  bool Grow(const fs::path& where) {
    return std::system(fmt::format("mount -o remount,size=256m {}", ShellQuote(where.string())).c_str()) == 0;
  }

  fs::path dir_;
  int runs_ = 0;
  std::vector<fs::path> mounts_;
  nlohmann::json reference_;
  std::string reference_best_;
};

// The output file system fills up at every point of a study in turn: with
// 1, 2, ... pages free the first write to fail is the lock's description,
// study.toml, case.toml, start.ckpt, history.csv's header or one of its
// lines, the best case, result.json, the report's data or the report. Each
// run ends with exit 1 naming ENOSPC; each resume reaches the reference.
TEST_F(FaultInjection, FullDiskAtEveryOutput) {
  Reference();
  if (!MountSmallDisk(dir_ / "probe", 1)) GTEST_SKIP() << "cannot mount a tmpfs here (needs root)";
  std::set<std::string> failed_at;
  int fitted = 0;
  for (int pages : {1, 2, 3, 4, 5, 6, 7, 8, 9, 12, 20, 40}) {
    const fs::path disk = dir_ / fmt::format("disk{}", pages), out = disk / "out";
    ASSERT_TRUE(MountSmallDisk(disk, pages));
    const CliRun r = Optimize(out, false);
    const std::string what = fmt::format("{} pages", pages);
    std::string where = "(fitted)";
    if (r.exit_code == 0) {
      ++fitted;
    } else {
      ExpectCleanFailure(r, out, "No space left on device", what);
      // The file the error names: the text after the last "out/" up to a quote.
      const size_t at = r.err.rfind("out/");
      where = at == std::string::npos ? "?" : r.err.substr(at + 4, r.err.find_first_of("':. ", at + 4) - at - 4);
      failed_at.insert(where);
    }
    ASSERT_TRUE(Grow(disk));
    const int recorded = ExpectResumedToReference(out, what);
    fmt::print("  {:>2} pages free: exit {}, failed at {}; resumed with {} evaluations recorded\n", pages,
               r.exit_code, where, recorded);
  }
  // The sweep reached several outputs, not one failure repeated.
  EXPECT_GE(failed_at.size(), 4u) << fmt::format("{}", fmt::join(failed_at, ", "));
  EXPECT_LT(fitted, 12);
}

// An I/O error (EIO) on each kind of output, on its writes and on its fsync.
TEST_F(FaultInjection, IoErrorOnEachOutput) {
  Reference();
  // (file, calls, the matching calls that succeed first): history.csv's
  // header, then its third entry.
  struct Fault {
    std::string file, op;
    int skip = 0;
  };
  const std::vector<Fault> faults = {
      {"study.toml", "write"},       {"case.toml", "write"},        {"start.ckpt", "write"},
      {"history.csv", "write"},      {"history.csv", "fsync"},      {"history.csv", "write", 3},
      {"history.csv", "fsync", 3},   {"best_case.toml", "write"},   {"best_start.ckpt", "write"},
      {"result.json", "write"},      {"result.json", "fsync"},      {"report_data.json", "write"},
      {"report.html", "write"}};
  for (const auto& [file, op, skip] : faults) {
    const std::string what = fmt::format("{} {} after {}", file, op, skip);
    const fs::path out = dir_ / fmt::format("eio_{}_{}_{}", file, op, skip);
    const CliRun r = Optimize(out, false, EioEnv(out / file, op, skip));
    ExpectCleanFailure(r, out, "Input/output error", what);
    EXPECT_NE(r.err.find(file), std::string::npos) << what << ": the error names the file: " << r.err;
    const int recorded = ExpectResumedToReference(out, what);
    fmt::print("  EIO on {:<16} {:<5} after {} calls: exit {}; resumed with {} evaluations recorded\n", file, op,
               skip, r.exit_code, recorded);
  }
}

// EIO on each of a simulation's outputs (the re-runnable case, the summary,
// the time series, the checkpoint), on write and on fsync: exit 1 naming
// the file, no temporary left, nothing half-written; run again without the
// fault, the outputs are the unfaulted run's byte for byte.
TEST_F(FaultInjection, IoErrorOnEachSimulationOutput) {
  const auto simulate = [&](const fs::path& out, const std::vector<std::string>& env) {
    return Run({"simulate", (dir_ / "case.toml").string(), "--out", out.string(), "--quiet", "--checkpoint-out",
                (out / "final.ckpt").string()},
               env);
  };
  // summary.json less its wall time.
  const auto Summary = [](const fs::path& out) {
    nlohmann::json j = nlohmann::json::parse(ReadText(out / "summary.json"));
    j.erase("wall_time_s");
    return j;
  };
  const fs::path reference = dir_ / "sim_reference";
  ASSERT_EQ(simulate(reference, {}).exit_code, 0);
  const std::vector<std::string> files = {"case.toml", "summary.json", "timeseries.csv", "final.ckpt"};
  int k = 0;
  for (const std::string& file : files)
    for (const char* op : {"write", "fsync"}) {
      const std::string what = fmt::format("simulate: EIO on {} {}", file, op);
      const fs::path out = dir_ / fmt::format("sim{}", k++);
      const CliRun r = simulate(out, EioEnv(out / file, op));
      ExpectCleanFailure(r, out, "Input/output error", what);
      EXPECT_NE(r.err.find(file), std::string::npos) << what << ": " << r.err;
      EXPECT_FALSE(fs::exists(out / file)) << what << ": written though its write failed";
      ASSERT_EQ(simulate(out, {}).exit_code, 0) << what;
      EXPECT_EQ(ReadText(out / "timeseries.csv"), ReadText(reference / "timeseries.csv")) << what;
      EXPECT_EQ(ReadText(out / "final.ckpt"), ReadText(reference / "final.ckpt")) << what;
      EXPECT_EQ(Summary(out), Summary(reference)) << what;
      fmt::print("  {}: exit {}, no temporary; re-run identical\n", what, r.exit_code);
    }
}

// A case too large for the memory available is refused before anything is
// built or written, with the estimate and the limit (here a cap of 2000 MB
// and 1000 MB, as on a smaller machine or a shared node); so is an adjoint
// gradient whose checkpoints would not fit.
TEST_F(FaultInjection, CasesBeyondTheMemoryAreRefusedBeforeTheRun) {
  // About 1.4 million triangles (0.03 m in a 40 m x 14 m basin).
  std::string fine = "name = \"fine\"\n" + testing::QuadCrewTables("flow", 5.8) + R"(
[mesh]
x_min_m = -25.0
x_max_m = 15.0
y_min_m = -7.0
y_max_m = 7.0
spacing_m = 0.03
[run]
steps_per_stroke = 30
fixed_strokes = 1
average_strokes = 1
)";
  WriteText(dir_ / "fine.toml", fine);
  const auto t0 = std::chrono::steady_clock::now();
  const CliRun r = Run({"simulate", (dir_ / "fine.toml").string(), "--out", (dir_ / "fine").string()},
                       {"ROWFLOW_MEMORY_LIMIT_MB=2000"});
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("mesh.spacing_m = 0.03: the flow solver's"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("triangles"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("GB, more than the"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ROWFLOW_MEMORY_LIMIT_MB = 2000"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nothing was written"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "fine"));
  fmt::print("  {}: refused in {:.2f} s\n", r.err.substr(0, r.err.find('\n')), seconds);

  // A long adjoint run allowed 100 GB of checkpoints: 20 strokes of 300
  // steps keep 6001 states of the CI quad (0.22 MB each, 1.3 GB).
  WriteText(dir_ / "long.toml", "name = \"long\"\n" + testing::QuadCrewTables("flow", 5.8) +
                                    testing::QuadCiMeshTables() + R"(
[run]
steps_per_stroke = 300
fixed_strokes = 20
average_strokes = 1
[gradient]
checkpoint_memory_mb = 100000
)");
  const CliRun g = Run({"gradient", (dir_ / "long.toml").string(), "--objective", "mean_speed_m_s", "--out",
                        (dir_ / "long").string(), "--quiet"},
                       {"ROWFLOW_MEMORY_LIMIT_MB=1000"});
  EXPECT_EQ(g.exit_code, 2) << g.err;
  EXPECT_NE(g.err.find("gradient.checkpoint_memory_mb = 100000: the adjoint sweep's 6001 stored states"),
            std::string::npos)
      << g.err;
  EXPECT_NE(g.err.find("ROWFLOW_MEMORY_LIMIT_MB = 1000"), std::string::npos) << g.err;
  EXPECT_FALSE(fs::exists(dir_ / "long"));
  fmt::print("  {}\n", g.err.substr(0, g.err.find('\n')));
}

// A second process given the same --out is refused by the first's lock,
// naming its pid; once the first is killed, the directory resumes at once.
TEST_F(FaultInjection, SecondProcessOnTheSameOutIsRefused) {
  // Longer evaluations (12 strokes each), so that the first is still running.
  std::string study = kStudy;
  study.replace(study.find("fixed_strokes = 2"), 17, "fixed_strokes = 12");
  WriteText(dir_ / "study.toml", study);
  const fs::path out = dir_ / "shared_out";
  const pid_t first = ::fork();
  ASSERT_GE(first, 0);
  if (first == 0) {
    const std::string log = (dir_ / "first.log").string();
    if (!std::freopen(log.c_str(), "w", stdout) || !std::freopen(log.c_str(), "a", stderr)) ::_exit(3);
    ::execl(ROWFLOW_BINARY, ROWFLOW_BINARY, "optimize", (dir_ / "study.toml").c_str(), "--out", out.c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait until the first holds the lock and has begun its record.
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(out / "history.csv") &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(fs::exists(out / "history.csv"));
  const CliRun second = Optimize(out, true);
  int status = 0;
  ASSERT_EQ(::waitpid(first, &status, WNOHANG), 0) << "the first run ended before the second was refused";
  EXPECT_EQ(second.exit_code, 2) << second.err;
  EXPECT_NE(second.err.find(fmt::format("in use by another run (pid {}", first)), std::string::npos) << second.err;
  ::kill(first, SIGKILL);
  ::waitpid(first, &status, 0);
  EXPECT_TRUE(WIFSIGNALED(status));
  // No stale lock: the killed run's directory resumes at once, to its end.
  const CliRun resumed = Optimize(out, true);
  EXPECT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(resumed.err.find("in use by another run"), std::string::npos) << resumed.err;
}

// An evaluation whose objective is NaN in a result the model marked ok is
// recorded as a failed evaluation naming the cause; NLopt's rule then stops
// the study (termination FAILED_EVALUATION, exit 1, result.json written),
// and a resume replays the record to the same end.
TEST_F(FaultInjection, NanEvaluationIsRecordedAsFailed) {
  WriteText(dir_ / "study.toml", "name = \"nan\"\n[problem]\nanalytic = \"rosenbrock_nan\"\n[algorithm]\n"
                                 "name = \"LD_SLSQP\"\nmax_evaluations = 200\n");
  const fs::path out = dir_ / "nan";
  const CliRun r = Optimize(out, false);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  const nlohmann::json j = nlohmann::json::parse(ReadText(out / "result.json"));
  EXPECT_EQ(j["termination"], "FAILED_EVALUATION");
  EXPECT_NE(j["message"].get<std::string>().find("not a finite result: the objective rosenbrock is nan"),
            std::string::npos)
      << j["message"];
  const std::string history = ReadText(out / "history.csv");
  EXPECT_NE(history.find(",0,"), std::string::npos);  // an entry with ok = 0
  EXPECT_NE(history.find("not a finite result"), std::string::npos);
  const std::string result = ReadText(out / "result.json");
  const CliRun again = Optimize(out, true);
  EXPECT_EQ(again.exit_code, 1) << again.err;
  const nlohmann::json k = nlohmann::json::parse(ReadText(out / "result.json"));
  EXPECT_EQ(k["evaluations"]["new_in_this_run"].get<int>(), 0);
  EXPECT_EQ(k["variables"].dump(), j["variables"].dump());
  EXPECT_EQ(k["message"], j["message"]);
}

// Starts `rowflow args...` as its own process group (standard output and
// error in `log`); the caller kills the group.
pid_t Spawn(const std::vector<std::string>& argv, const fs::path& log) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  ::setpgid(0, 0);
  if (!std::freopen(log.c_str(), "w", stdout) || !std::freopen(log.c_str(), "a", stderr)) ::_exit(3);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  ::execvp(args[0], args.data());
  ::_exit(127);
}

// Waits (at most two minutes) until count() reaches n; false if the
// process ended or the time ran out first.
template <typename Count>
bool WaitFor(pid_t pid, int n, Count count) {
  const auto t0 = std::chrono::steady_clock::now();
  while (count() < n) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(120)) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// Kills `pid`'s process group and every process whose command line names
// `marker` (MPI ranks run in process groups of their own), and waits until
// none is left.
void KillAll(pid_t pid, const std::string& marker) {
  ::kill(-pid, SIGKILL);
  const std::string pattern = ShellQuote(marker);
  std::system(("pkill -KILL -f " + pattern).c_str());
  int status = 0;
  ::waitpid(pid, &status, 0);
  for (int k = 0; k < 2000 && std::system(("pgrep -f " + pattern + " >/dev/null").c_str()) == 0; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
}

int CountFiles(const fs::path& dir, const std::string& suffix) {
  int n = 0;
  if (!fs::exists(dir)) return 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().filename().string().ends_with(suffix);
  return n;
}

// A CSV line's fields (the records' x and flag columns are never quoted).
std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> f;
  for (size_t at = 0;;) {
    const size_t c = line.find(',', at);
    f.push_back(line.substr(at, c - at));
    if (c == std::string::npos) return f;
    at = c + 1;
  }
}

// The whole lines of each of a sensitivity run's records
// (DIR/evaluations/rank_*.csv), by file.
using RecordLines = std::map<std::string, std::vector<std::string>>;
RecordLines ReadRecords(const fs::path& out) {
  RecordLines records;
  for (const auto& e : fs::directory_iterator(out / "evaluations")) {
    const std::string text = ReadText(e.path());
    std::vector<std::string>& lines = records[e.path().string()];
    for (size_t at = 0, nl; (nl = text.find('\n', at)) != std::string::npos; at = nl + 1)
      lines.push_back(text.substr(at, nl - at));
  }
  return records;
}

// The entries of `records` as "gradient|x1,x2,..." (the gradient flag and
// the x columns, as written), past the first lines of each file that
// `before` holds (none: all entries).
std::set<std::string> RecordedPoints(const RecordLines& records, const RecordLines& before = {}) {
  std::set<std::string> points;
  for (const auto& [file, lines] : records) {
    if (lines.size() < 2) continue;
    const std::vector<std::string> header = Fields(lines[1]);
    const auto b = before.find(file);
    for (size_t k = std::max<size_t>(2, b == before.end() ? 0 : b->second.size()); k < lines.size(); ++k) {
      const std::vector<std::string> f = Fields(lines[k]);
      std::string key = f[2] + "|";
      for (size_t c = 0; c < header.size() && c < f.size(); ++c)
        if (header[c].rfind("x:", 0) == 0) key += f[c] + ",";
      points.insert(key);
    }
  }
  return points;
}

// calibrated.json less what a resumed run reports differently by design:
// the costs of this run (forward runs, sweeps, times) and its store counts.
// Paths inside the output directory are written as OUT/...
nlohmann::json CalibrationNumbers(const fs::path& path) {
  std::string text = ReadText(path);
  const std::string dir = path.parent_path().string();
  for (size_t at; (at = text.find(dir)) != std::string::npos;) text.replace(at, dir.size(), "OUT");
  nlohmann::json j = nlohmann::json::parse(text);
  for (const char* k : {"forward_runs", "tangent_sweeps", "wall_time_s", "total_wall_time_s", "points_from_store",
                        "points_rejected_from_store", "forward_units_per_iteration", "tangent_sweep_forward_units",
                        "command", "generated", "history"})
    j.erase(k);
  return j;
}

// A calibration (the CI quad's friction scale from its synthesized waves)
// killed with SIGKILL after a random number of its points, resumed with
// --resume: the same calibrated.json bit for bit, and no finished point run
// again (at most the one in progress).
TEST_F(FaultInjection, KilledCalibrationResumesBitIdentically) {
  WriteText(dir_ / "quad.toml", "name = \"ci_quad\"\n" + testing::QuadCrewTables("flow", 5.8) +
                                    testing::QuadCiMeshTables() +
                                    "[run]\nsteps_per_stroke = 30\nfixed_strokes = 1\naverage_strokes = 1\n");
  ASSERT_EQ(Run({"synthesize", (dir_ / "quad.toml").string(), "--out", (dir_ / "waves.nc").string(), "--noise-m",
                 "0.001", "--fov", "-6,6,-2,2", "--pixel-m", "0.25", "--seed", "3", "--quiet"})
                .exit_code,
            0);
  WriteText(dir_ / "calibrate.toml", R"(case = "quad.toml"
[data]
waves = "waves.nc"
[[parameters]]
name = "drag.friction_scale"
initial = 0.102375
lower = 0.039375
upper = 0.1575
)");
  const auto calibrate = [&](const fs::path& out, bool resume) {
    std::vector<std::string> a = {"calibrate", (dir_ / "calibrate.toml").string(), "--out", out.string(), "--quiet"};
    if (resume) a.push_back("--resume");
    return Run(a);
  };
  const CliRun whole = calibrate(dir_ / "whole", false);
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  const nlohmann::json reference = CalibrationNumbers(dir_ / "whole" / "calibrated.json");
  const int total_runs =
      nlohmann::json::parse(ReadText(dir_ / "whole" / "calibrated.json"))["forward_runs"].get<int>();
  const int total_points = CountFiles(dir_ / "whole" / "points", ".point");
  ASSERT_GE(total_points, 4);
  for (int kill_after : {testing::RandomKillPoint(1, total_points - 1)}) {
    const fs::path out = dir_ / fmt::format("killed{}", kill_after);
    const pid_t pid = Spawn({ROWFLOW_BINARY, "calibrate", (dir_ / "calibrate.toml").string(), "--out", out.string(),
                             "--quiet"},
                            dir_ / fmt::format("killed{}.log", kill_after));
    ASSERT_TRUE(WaitFor(pid, kill_after, [&] { return CountFiles(out / "points", ".point"); }))
        << "the calibration ended before " << kill_after << " points";
    KillAll(pid, out.string());
    const int stored = CountFiles(out / "points", ".point");
    const CliRun refused = calibrate(out, false);
    EXPECT_EQ(refused.exit_code, 2) << refused.err;
    EXPECT_NE(refused.err.find("--resume"), std::string::npos) << refused.err;
    const CliRun resumed = calibrate(out, true);
    ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
    const nlohmann::json j = nlohmann::json::parse(ReadText(out / "calibrated.json"));
    EXPECT_EQ(CalibrationNumbers(out / "calibrated.json"), reference) << "killed after " << kill_after;
    const int from_store = j["points_from_store"].get<int>(), runs = j["forward_runs"].get<int>();
    EXPECT_GE(from_store, stored - 1);
    EXPECT_LE(runs, total_runs - from_store + 1);
    EXPECT_TRUE(Temporaries(out / "points").empty());
    fmt::print("  calibration killed after {} of {} stored points: resumed with {} from the store, {} forward "
               "runs (uninterrupted {})\n",
               stored, total_points, from_store, runs, total_runs);

    // EIO on each of the finished calibration's outputs (and a full disk
    // under the NetCDF one), resumed from its store: exit 1 naming the file
    // and the cause, no temporary; resumed again without the fault, the same
    // numbers.
    const std::vector<std::pair<std::string, int>> faults = {
        {"calibrated.json", EIO}, {"best_case.toml", EIO},    {"modelled.nc", EIO},
        {"modelled.nc", ENOSPC},  {"report_data.json", EIO}, {"report.html", EIO}};
    for (const auto& [file, error] : faults) {
      const std::string what = fmt::format("calibrate: {} on {}", error == EIO ? "EIO" : "ENOSPC", file);
      std::vector<std::string> a = {"calibrate", (dir_ / "calibrate.toml").string(), "--out", out.string(),
                                    "--quiet", "--resume"};
      const CliRun faulted = Run(a, EioEnv(out / file, "write", 0, error));
      ExpectCleanFailure(faulted, out, error == EIO ? "Input/output error" : "No space left on device", what);
      EXPECT_NE(faulted.err.find(file), std::string::npos) << what << ": " << faulted.err;
      const CliRun again = calibrate(out, true);
      ASSERT_EQ(again.exit_code, 0) << what << ": " << again.err;
      EXPECT_EQ(CalibrationNumbers(out / "calibrated.json"), reference) << what;
      fmt::print("  {}: exit {}; resumed to the same numbers\n", what, faulted.exit_code);
    }
  }
}

// A sensitivity study (the surge-only quad: Morris, Sobol, DGSM) on two MPI
// ranks killed with SIGKILL (mpirun and both ranks) after a random number of evaluations,
// resumed on two ranks: report.json's numbers bit for bit as the
// uninterrupted run's, and each whole line of the killed records one
// evaluation fewer than the uninterrupted run made.
TEST_F(FaultInjection, KilledSensitivityBatchOnTwoRanksResumes) {
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  WriteText(dir_ / "sensitivity.toml", R"(name = "surge_quad_sensitivity"
outputs = ["mean_speed_m_s"]
[problem]
case = "case.toml"
[run]
fixed_strokes = 2
average_strokes = 1
start = "periodic"
[[parameters]]
name = "crew.rower_3.phase_offset"
lower = -0.03
upper = 0.03
[[parameters]]
name = "drag.ittc_a"
distribution = "normal"
mean = 0.075
std = 0.004
[local]
verify = false
[morris]
trajectories = 4
[sobol]
base_samples = 16
bootstrap_resamples = 100
[dgsm]
samples = 4
[batch]
threads = 1
)");
  const auto argv = [&](const fs::path& out, bool resume) {
    std::vector<std::string> a = testing::MpirunCommand(2, ROWFLOW_BINARY);
    a.insert(a.end(), {"sensitivity", (dir_ / "sensitivity.toml").string(), "--out", out.string()});
    if (resume) a.push_back("--resume");
    return a;
  };
  const auto run = [&](const fs::path& out, bool resume) {
    const std::vector<std::string> a = argv(out, resume);
    return testing::RunCli(a[0], std::vector<std::string>(a.begin() + 1, a.end()), dir_, out.filename().string());
  };
  const auto recorded = [](const fs::path& out) {
    int n = 0;
    for (const char* rank : {"rank_0.csv", "rank_1.csv"})
      if (fs::exists(out / "evaluations" / rank)) n += std::max(0, WholeLines(out / "evaluations" / rank) - 2);
    return n;
  };
  const auto numbers = [](const fs::path& report) {
    nlohmann::json j = nlohmann::json::parse(ReadText(report));
    j.erase("provenance");
    for (const char* k : {"wall_time_s", "phases", "new", "from_record"}) j["evaluations"].erase(k);
    return j;
  };
  const CliRun whole = run(dir_ / "whole", false);
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  const nlohmann::json reference = numbers(dir_ / "whole" / "report.json");
  const int whole_new = nlohmann::json::parse(ReadText(dir_ / "whole" / "report.json"))["evaluations"]["new"];
  const int kill_after = testing::RandomKillPoint(2, whole_new - 4);
  const fs::path out = dir_ / "killed";
  const pid_t pid = Spawn(argv(out, false), dir_ / "killed.log");
  ASSERT_TRUE(WaitFor(pid, kill_after, [&] { return recorded(out); })) << ReadText(dir_ / "killed.log");
  KillAll(pid, out.string());
  const int lines = recorded(out);
  const RecordLines killed = ReadRecords(out);
  const std::set<std::string> killed_points = RecordedPoints(killed);
  const CliRun resumed = run(out, true);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err << resumed.out;
  const nlohmann::json j = nlohmann::json::parse(ReadText(out / "report.json"));
  EXPECT_EQ(numbers(out / "report.json"), reference);
  // No point the killed run recorded was evaluated again (with a gradient
  // only where the recorded one had none).
  EXPECT_GE(j["evaluations"]["from_record"].get<int>(), lines);
  const std::set<std::string> again = RecordedPoints(ReadRecords(out), killed);
  for (const std::string& p : again) EXPECT_EQ(killed_points.count(p), 0u) << "evaluated again: " << p;
  fmt::print("  sensitivity on 2 ranks killed after {} recorded evaluations of {}: resumed with {} new\n", lines,
             whole_new, j["evaluations"]["new"].get<int>());

  // EIO on the finished study's report, resumed from its records: exit 1
  // naming the file; resumed again, the same numbers and no evaluation.
  for (const char* file : {"report.json", "report.html"}) {
    const std::string what = fmt::format("sensitivity: EIO on {}", file);
    // argv's "env ASAN_OPTIONS=... mpirun ...", the fault's variables added
    // to the same env and its ASAN_OPTIONS merged into the ranks' (a second
    // env would replace them).
    std::vector<std::string> a = argv(out, true);
    ASSERT_EQ(a[0], "env");
    for (const std::string& e : EioEnv(out / file, "write"))
      if (e.rfind("ASAN_OPTIONS=", 0) != 0) a.insert(a.begin() + 1, e);
    for (std::string& w : a)
      if (w.rfind("ASAN_OPTIONS=", 0) == 0) {
        w.insert(std::string("ASAN_OPTIONS=").size(), "verify_asan_link_order=0:");
        break;
      }
    const CliRun faulted =
        testing::RunCli(a[0], std::vector<std::string>(a.begin() + 1, a.end()), dir_, fmt::format("eio_{}", file));
    ExpectCleanFailure(faulted, out, "Input/output error", what);
    EXPECT_NE(faulted.err.find(file), std::string::npos) << what << ": " << faulted.err;
    const CliRun again = run(out, true);
    ASSERT_EQ(again.exit_code, 0) << what << ": " << again.err;
    EXPECT_EQ(numbers(out / "report.json"), reference) << what;
    EXPECT_EQ(nlohmann::json::parse(ReadText(out / "report.json"))["evaluations"]["new"].get<int>(), 0) << what;
    fmt::print("  {}: exit {}; resumed to the same numbers with no new evaluation\n", what, faulted.exit_code);
  }
}

}  // namespace
}  // namespace rowflow
