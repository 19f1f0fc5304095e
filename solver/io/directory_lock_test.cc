#include "solver/io/directory_lock.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace rowflow::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("rowflow_lock_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// flock locks belong to open file descriptions: a second Acquire in the same
// process is refused like another process's would be.
TEST(DirectoryLock, SecondHolderIsRefusedNamingTheFirst) {
  const fs::path dir = TempDir("second");
  std::string error;
  auto first = DirectoryLock::Acquire(dir, "rowflow optimize a.toml", &error);
  ASSERT_TRUE(first) << error;
  auto second = DirectoryLock::Acquire(dir, "rowflow optimize b.toml", &error);
  EXPECT_FALSE(second);
  EXPECT_THAT(error, HasSubstr("in use by another run"));
  EXPECT_THAT(error, HasSubstr("pid " + std::to_string(::getpid()) + ", rowflow optimize a.toml"));
  first.reset();
  auto third = DirectoryLock::Acquire(dir, "rowflow optimize c.toml", &error);
  EXPECT_TRUE(third) << error;
  fs::remove_all(dir);
}

// A holder killed with SIGKILL leaves no stale lock.
TEST(DirectoryLock, KilledHolderReleasesTheLock) {
  const fs::path dir = TempDir("killed");
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::string error;
    auto lock = DirectoryLock::Acquire(dir, "child", &error);
    const char c = lock ? 'y' : 'n';
    if (::write(ready[1], &c, 1) != 1) ::_exit(3);
    ::pause();
    ::_exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  ASSERT_EQ(c, 'y');
  std::string error;
  EXPECT_FALSE(DirectoryLock::Acquire(dir, "parent", &error));
  EXPECT_THAT(error, HasSubstr("pid " + std::to_string(child) + ", child"));
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_TRUE(DirectoryLock::Acquire(dir, "parent", &error)) << error;
  ::close(ready[0]);
  ::close(ready[1]);
  fs::remove_all(dir);
}

TEST(DirectoryLock, MissingDirectoryIsNamed) {
  std::string error;
  EXPECT_FALSE(DirectoryLock::Acquire("/nonexistent/out", "x", &error));
  EXPECT_THAT(error, HasSubstr("/nonexistent/out/.rowflow.lock"));
}

}  // namespace
}  // namespace rowflow::io
