#include "solver/io/atomic_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <stdexcept>
#include <string>
#include <system_error>

namespace rowflow::io {

namespace {

namespace fs = std::filesystem;

std::string ErrnoText(int err) { return std::system_category().message(err); }

[[noreturn]] void Fail(const fs::path& path, const std::string& what, int err) {
  throw std::runtime_error(fmt::format("cannot write '{}': {}: {}", path.string(), what,
                                       ErrnoText(err)));
}

// Makes the rename of an entry of `dir` durable. File systems that cannot
// sync a directory (EINVAL) are accepted: the rename is still atomic there.
void SyncDirectory(const fs::path& path) {
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) Fail(path, fmt::format("open directory '{}' to sync it", dir.string()), errno);
  if (::fsync(fd) != 0 && errno != EINVAL) {
    const int err = errno;
    ::close(fd);
    Fail(path, fmt::format("fsync directory '{}'", dir.string()), err);
  }
  ::close(fd);
}

}  // namespace

void WriteFileAtomically(const fs::path& path, std::string_view contents) {
  const fs::path tmp(path.string() + ".tmp." + std::to_string(::getpid()));

  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) Fail(path, fmt::format("create temporary '{}'", tmp.string()), errno);

  // Closes (if still open) and removes the temporary, then throws.
  auto abandon = [&](const std::string& what, int err) {
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    Fail(path, what, err);
  };

  const char* data = contents.data();
  std::size_t left = contents.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      abandon(fmt::format("write temporary '{}'", tmp.string()), errno);
    }
    data += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) abandon(fmt::format("fsync temporary '{}'", tmp.string()), errno);
  const int close_result = ::close(fd);
  fd = -1;
  if (close_result != 0)
    abandon(fmt::format("close temporary '{}'", tmp.string()), errno);

  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) abandon(fmt::format("rename temporary '{}' over it", tmp.string()), ec.value());

  SyncDirectory(path);
}

void WriteJsonAtomically(const fs::path& path, const nlohmann::json& value, int indent) {
  std::string text = value.dump(indent);
  text += '\n';
  WriteFileAtomically(path, text);
}

}  // namespace rowflow::io
