// One run per output directory: a study, calibration or sensitivity run
// holds an exclusive lock on DIR/.rowflow.lock (flock(2)) for as long as it
// writes there, so that a second process given the same --out is refused
// instead of interleaving its records with the first's. The kernel releases
// the lock when the holder exits, however it exits (kill -9 included): a
// killed run leaves no stale lock, and --resume takes it again at once.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

namespace rowflow::io {

class DirectoryLock {
 public:
  // Takes the lock of `dir` (which must exist) for this process; the lock
  // file then holds the pid and `holder` (what the process is, e.g.
  // "rowflow optimize study.toml"). Null with *error set when another
  // process holds it (naming that process's pid and what it is) or the lock
  // file cannot be created (naming the path and the errno text).
  static std::unique_ptr<DirectoryLock> Acquire(const std::filesystem::path& dir, const std::string& holder,
                                                std::string* error);
  ~DirectoryLock();  // releases the lock; the file stays (harmless)
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

  // The lock file's name inside the directory.
  static constexpr const char* kFileName = ".rowflow.lock";

 private:
  explicit DirectoryLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace rowflow::io
