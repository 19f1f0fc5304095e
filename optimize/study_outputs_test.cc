#include "optimize/study_outputs.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>

namespace rowflow::optimize {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class StudyOutputsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rowflow_study_outputs_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path Script(const std::string& name, const std::string& body) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << body;
    return p;
  }
  fs::path dir_;
};

TEST_F(StudyOutputsTest, ListsOnlyFilesThatExist) {
  const auto started = std::filesystem::file_time_type::clock::now();
  std::ofstream(dir_ / "result.json") << "{}";
  std::ofstream(dir_ / "best_case.toml") << "";
  EXPECT_EQ(WrittenFilesLine(dir_, {"result.json", "best_case.toml", "report.html"}, started),
            "wrote " + dir_.string() + "/result.json and best_case.toml; not written: report.html");
  EXPECT_EQ(WrittenFilesLine(dir_, {"a", "b"}, started), "wrote nothing; not written: a and b");
}

// A resumed run's directory holds the previous run's files: those this run
// did not write again are not listed as written.
TEST_F(StudyOutputsTest, APreviousRunsFilesAreNotListedAsWritten) {
  std::ofstream(dir_ / "report.json") << "{}";
  std::ofstream(dir_ / "report.html") << "";
  const auto started = std::filesystem::last_write_time(dir_ / "report.html") + std::chrono::seconds(1);
  std::filesystem::last_write_time(dir_ / "report.json", started);
  EXPECT_EQ(WrittenFilesLine(dir_, {"report.json", "report.html"}, started),
            "wrote " + dir_.string() + "/report.json; not written: report.html");
}

TEST_F(StudyOutputsTest, ReportThatWritesItsHtmlSucceeds) {
  const fs::path script = Script("ok.py", "import sys\nopen(sys.argv[2], 'w').write('<html/>')\n");
  const ReportOutcome r = WriteAndRenderReport({{"a", 1}}, dir_ / "data.json", script.string(), dir_ / "r.html");
  EXPECT_TRUE(r.ok) << r.error;
  EXPECT_TRUE(fs::exists(dir_ / "data.json"));
}

TEST_F(StudyOutputsTest, FailedScriptOrMissingHtmlIsAnError) {
  const fs::path fails = Script("fails.py", "import sys\nsys.exit(3)\n");
  ReportOutcome r = WriteAndRenderReport({{"a", 1}}, dir_ / "data.json", fails.string(), dir_ / "r.html");
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.error, HasSubstr("exited 3"));
  const fs::path silent = Script("silent.py", "pass\n");
  r = RenderReport(dir_ / "data.json", silent.string(), dir_ / "r.html");
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.error, HasSubstr("does not exist"));
}

TEST_F(StudyOutputsTest, DataThatCannotBeWrittenIsAnErrorNotAnException) {
  const fs::path ok = Script("ok.py", "import sys\nopen(sys.argv[2], 'w').write('<html/>')\n");
  const ReportOutcome r =
      WriteAndRenderReport({{"a", 1}}, dir_ / "no_such_dir" / "data.json", ok.string(), dir_ / "r.html");
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.error, HasSubstr("could not be written"));
  EXPECT_FALSE(fs::exists(dir_ / "r.html"));
}

}  // namespace
}  // namespace rowflow::optimize
