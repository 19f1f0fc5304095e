// An LD_PRELOAD library for the fault-injection tests: write(2), pwrite(2),
// writev(2) and fsync(2)/fdatasync(2) on files whose path contains
// $ROWFLOW_FAULT_PATH fail with errno $ROWFLOW_FAULT_ERRNO (default EIO).
// $ROWFLOW_FAULT_OP chooses the calls: "write" (write, pwrite, writev),
// "fsync" (fsync, fdatasync) or "any" (the default). $ROWFLOW_FAULT_SKIP
// (default 0) matching calls of each process succeed before the first
// fails: a record's header and first lines written, a later line refused.
// Every other call goes to the C library unchanged. A file's path is read
// from /proc/self/fd at each call; the only state is the count of matching
// calls.
#include <dlfcn.h>
#include <errno.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace {

template <typename F>
F Next(const char* name) {
  return reinterpret_cast<F>(::dlsym(RTLD_NEXT, name));
}

// True when a call of kind `op` ("write" or "fsync") on fd is to fail.
bool Faulty(int fd, const char* op) {
  const char* pattern = std::getenv("ROWFLOW_FAULT_PATH");
  if (pattern == nullptr || *pattern == '\0') return false;
  const char* which = std::getenv("ROWFLOW_FAULT_OP");
  if (which != nullptr && std::strcmp(which, "any") != 0 && std::strcmp(which, op) != 0) return false;
  char link[64], path[4096];
  std::snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  const ssize_t n = ::readlink(link, path, sizeof path - 1);
  if (n <= 0) return false;
  path[n] = '\0';
  if (std::strstr(path, pattern) == nullptr) return false;
  static std::atomic<long> matched{0};
  const char* skip = std::getenv("ROWFLOW_FAULT_SKIP");
  return matched++ >= (skip != nullptr ? std::atol(skip) : 0L);
}

int FaultErrno() {
  const char* e = std::getenv("ROWFLOW_FAULT_ERRNO");
  return e != nullptr && *e != '\0' ? std::atoi(e) : EIO;
}

}  // namespace

extern "C" {

ssize_t write(int fd, const void* buf, size_t count) {
  static const auto next = Next<ssize_t (*)(int, const void*, size_t)>("write");
  if (Faulty(fd, "write")) {
    errno = FaultErrno();
    return -1;
  }
  return next(fd, buf, count);
}

ssize_t pwrite(int fd, const void* buf, size_t count, off_t offset) {
  static const auto next = Next<ssize_t (*)(int, const void*, size_t, off_t)>("pwrite");
  if (Faulty(fd, "write")) {
    errno = FaultErrno();
    return -1;
  }
  return next(fd, buf, count, offset);
}

ssize_t pwrite64(int fd, const void* buf, size_t count, off_t offset) {
  static const auto next = Next<ssize_t (*)(int, const void*, size_t, off_t)>("pwrite64");
  if (Faulty(fd, "write")) {
    errno = FaultErrno();
    return -1;
  }
  return next(fd, buf, count, offset);
}

ssize_t writev(int fd, const struct iovec* iov, int iovcnt) {
  static const auto next = Next<ssize_t (*)(int, const struct iovec*, int)>("writev");
  if (Faulty(fd, "write")) {
    errno = FaultErrno();
    return -1;
  }
  return next(fd, iov, iovcnt);
}

int fsync(int fd) {
  static const auto next = Next<int (*)(int)>("fsync");
  if (Faulty(fd, "fsync")) {
    errno = FaultErrno();
    return -1;
  }
  return next(fd);
}

int fdatasync(int fd) {
  static const auto next = Next<int (*)(int)>("fdatasync");
  if (Faulty(fd, "fsync")) {
    errno = FaultErrno();
    return -1;
  }
  return next(fd);
}

}  // extern "C"
