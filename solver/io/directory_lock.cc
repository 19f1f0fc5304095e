#include "solver/io/directory_lock.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace rowflow::io {

std::unique_ptr<DirectoryLock> DirectoryLock::Acquire(const std::filesystem::path& dir, const std::string& holder,
                                                      std::string* error) {
  const std::filesystem::path path = dir / kFileName;
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    *error = fmt::format("cannot create the lock file '{}': {}", path.string(), std::strerror(errno));
    return nullptr;
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    std::string who(256, '\0');
    const ssize_t n = ::pread(fd, who.data(), who.size(), 0);
    who.resize(n > 0 ? static_cast<size_t>(n) : 0);
    while (!who.empty() && (who.back() == '\n' || who.back() == '\0')) who.pop_back();
    ::close(fd);
    if (err == EWOULDBLOCK)
      *error = fmt::format("output directory '{}' is in use by another run ({}): wait for it to end or choose "
                           "another --out",
                           dir.string(), who.empty() ? std::string("pid unknown") : who);
    else
      *error = fmt::format("cannot lock '{}': {}", path.string(), std::strerror(err));
    return nullptr;
  }
  const std::string text = fmt::format("pid {}, {}\n", ::getpid(), holder);
  // The holder's description is informative only: a failure to write it
  // leaves the lock held and the run unaffected.
  if (::ftruncate(fd, 0) == 0) {
    const ssize_t written = ::pwrite(fd, text.data(), text.size(), 0);
    (void)written;
  }
  return std::unique_ptr<DirectoryLock>(new DirectoryLock(fd));
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace rowflow::io
