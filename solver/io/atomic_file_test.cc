#include "solver/io/atomic_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace rowflow::io {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test under the system temporary directory; removed
// with its contents afterwards.
class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("rowflow_atomic_file_test_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static std::string Read(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }

  // Names of the leftover temporaries (*.tmp.*) in dir_.
  std::vector<std::string> Temporaries() const {
    std::vector<std::string> found;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      const std::string name = entry.path().filename().string();
      if (name.find(".tmp.") != std::string::npos) found.push_back(name);
    }
    return found;
  }

  fs::path dir_;
};

TEST_F(AtomicFileTest, WritesExactBytes) {
  const fs::path path = dir_ / "out.txt";
  const std::string contents("line 1\nline 2 \0 with a NUL\n", 27);
  WriteFileAtomically(path, contents);
  EXPECT_EQ(Read(path), contents);
  EXPECT_TRUE(Temporaries().empty());
}

TEST_F(AtomicFileTest, WritesEmptyFile) {
  const fs::path path = dir_ / "empty.txt";
  WriteFileAtomically(path, "");
  ASSERT_TRUE(fs::exists(path));
  EXPECT_EQ(fs::file_size(path), 0u);
}

TEST_F(AtomicFileTest, OverwritesLongerFileWithShorter) {
  const fs::path path = dir_ / "out.txt";
  WriteFileAtomically(path, std::string(10000, 'x'));
  WriteFileAtomically(path, "short\n");
  EXPECT_EQ(Read(path), "short\n");
  WriteFileAtomically(path, "again\n");
  EXPECT_EQ(Read(path), "again\n");
  EXPECT_TRUE(Temporaries().empty());
}

TEST_F(AtomicFileTest, ManyWritesLeaveOnlyTheTarget) {
  for (int k = 0; k < 20; ++k)
    WriteFileAtomically(dir_ / ("frame_" + std::to_string(k % 3) + ".txt"),
                        std::to_string(k));
  EXPECT_TRUE(Temporaries().empty());
  int files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 3);
  EXPECT_EQ(Read(dir_ / "frame_1.txt"), "19");
}

TEST_F(AtomicFileTest, ThrowsNamingThePathWhenTheDirectoryDoesNotExist) {
  const fs::path path = dir_ / "no_such_folder" / "out.txt";
  try {
    WriteFileAtomically(path, "data");
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path.string()), std::string::npos) << what;
    EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
  }
  EXPECT_FALSE(fs::exists(dir_ / "no_such_folder"));
  EXPECT_TRUE(Temporaries().empty());
}

TEST_F(AtomicFileTest, FailedRenameRemovesTheTemporaryAndKeepsTheTarget) {
  // A non-empty directory cannot be replaced by a file.
  const fs::path path = dir_ / "occupied";
  fs::create_directories(path / "child");
  try {
    WriteFileAtomically(path, "data");
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_directory(path / "child"));
  EXPECT_TRUE(Temporaries().empty());
}

TEST_F(AtomicFileTest, WritesJsonWithTrailingNewline) {
  const fs::path path = dir_ / "summary.json";
  const nlohmann::json value = {{"drag_N", 12.5}, {"name", "single"}, {"steps", {1, 2, 3}}};
  WriteJsonAtomically(path, value);
  const std::string text = Read(path);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(text, value.dump(2) + "\n");
  EXPECT_EQ(nlohmann::json::parse(text), value);

  WriteJsonAtomically(path, value, -1);
  EXPECT_EQ(Read(path), value.dump() + "\n");
  EXPECT_TRUE(Temporaries().empty());
}

}  // namespace
}  // namespace rowflow::io
