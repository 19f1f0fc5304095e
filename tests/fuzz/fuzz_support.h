// Shared pieces of the fuzz harnesses (tests/fuzz/*_fuzz.cc): the input
// bound, the input as text, and a per-process scratch directory for the
// readers that only take a path.
//
// Each harness defines LLVMFuzzerTestOneInput: it feeds the bytes to one
// reader and swallows the reader's documented refusals (std::exception and
// subclasses). Anything else -- a crash, a sanitizer report, a hang, a
// non-std exception (std::terminate) -- is a finding. Nothing is printed
// per execution.
//
// A line "// fuzz-max-len: N" in a harness is the -max_len scripts/fuzz
// passes to libFuzzer for it.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include "tests/test_support.h"

namespace rowflow::fuzz {

// Inputs above this are skipped (single executions stay fast).
constexpr size_t kMaxInputBytes = 1 << 20;

inline std::string Text(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// $ROWFLOW_FUZZ_TMP (or the system's temporary directory) /
// rowflow-fuzz-<name>-<pid>, created at construction and removed with
// everything in it at destruction (a function-local static: at exit).
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name) {
    const char* base = std::getenv("ROWFLOW_FUZZ_TMP");
    const std::filesystem::path root =
        base && *base ? std::filesystem::path(base) : std::filesystem::temp_directory_path();
    dir_ = root / ("rowflow-fuzz-" + name + "-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return dir_; }
  // Writes `bytes` to dir/file (replacing it) and returns the path.
  std::string Write(const std::string& file, const std::string& bytes) const {
    const std::filesystem::path p = dir_ / file;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return p.string();
  }
  std::string Write(const std::string& file, const uint8_t* data, size_t size) const {
    return Write(file, Text(data, size));
  }
  // Copies ROWFLOW_SOURCE_DIR/from to dir/to (the files a study refers to),
  // or writes an empty file when the source is missing.
  void CopySource(const std::string& from, const std::string& to) const {
    std::ifstream in(std::filesystem::path(ROWFLOW_SOURCE_DIR) / from, std::ios::binary);
    std::string bytes;
    if (in) bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    Write(to, bytes);
  }

 private:
  std::filesystem::path dir_;
};

// The scull checkpoint's envelope (solver/model/scull_checkpoint.cc).
inline constexpr const char* kCheckpointKind = "rowflow scull checkpoint";
inline constexpr int kCheckpointVersion = 2;

// The small surge-only quad (no flow: the ScullModel builds in well under a
// second) whose checkpoints the scull_checkpoint harness decodes; the case
// of tests/test_support.h's QuadCrewTables("surge_only", 5.8) with its CI
// mesh tables and 60 steps per stroke (solver/model/forward_model_test.cc).
inline std::string SurgeOnlyQuadCase() {
  return testing::QuadCrewTables("surge_only", 5.8, "subgrid_refinement = 2") + testing::QuadCiMeshTables() +
         "[run]\nsteps_per_stroke = 60\n";
}

// The evaluation-record harnesses' problem and study fingerprint.
inline constexpr const char* kRecordProblem = "rosenbrock_disk";
inline constexpr const char* kRecordFingerprint = "0123456789abcdef";

// The process's scratch directory (the first call's name; one per process).
inline const ScratchDir& Scratch(const std::string& name) {
  static const ScratchDir dir(name);
  return dir;
}

}  // namespace rowflow::fuzz
