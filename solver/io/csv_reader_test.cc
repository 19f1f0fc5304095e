// Numeric CSV tables by column name (solver/io/csv_reader.h): columns in
// any order with extras ignored, comments and blank lines skipped, and
// every error naming the file, the line and the column.
#include "solver/io/csv_reader.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/test_support.h"

namespace rowflow::io {
namespace {

const auto Write = testing::WriteTempFile;

std::string ErrorOf(const std::string& path, const std::vector<std::string>& cols, int min_rows = 1) {
  try {
    ReadCsvColumns(path, cols, "the test table", min_rows);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(CsvReader, ReadsColumnsByNameInAnyOrder) {
  const std::string p = Write("rowflow_csv_ok.csv", "# a comment\nb_m, extra, a_s\n1.5, 9, 0\n\n2.5, 9, 0.1\n");
  const CsvColumns t = ReadCsvColumns(p, {"a_s", "b_m"}, "the test table");
  ASSERT_EQ(t.num_rows(), 2);
  EXPECT_EQ(t["a_s"], (std::vector<double>{0.0, 0.1}));
  EXPECT_EQ(t["b_m"], (std::vector<double>{1.5, 2.5}));
  EXPECT_EQ(t.line_of_row, (std::vector<int>{3, 5}));
  EXPECT_NO_THROW(t.RequireIncreasing("a_s"));
}

TEST(CsvReader, ErrorsNameTheFileLineAndColumn) {
  const std::string missing = Write("rowflow_csv_missing.csv", "a_s\n0\n");
  EXPECT_NE(ErrorOf(missing, {"a_s", "b_m"}).find("rowflow_csv_missing.csv:1: column b_m: missing in the header"),
            std::string::npos);
  const std::string bad = Write("rowflow_csv_bad.csv", "a_s,b_m\n0,1\n0.1,x\n");
  EXPECT_NE(ErrorOf(bad, {"a_s", "b_m"}).find("rowflow_csv_bad.csv:3: column b_m: \"x\" is not a finite number"),
            std::string::npos)
      << ErrorOf(bad, {"a_s", "b_m"});
  const std::string nan = Write("rowflow_csv_nan.csv", "a_s,b_m\n0,nan\n");
  EXPECT_NE(ErrorOf(nan, {"a_s", "b_m"}).find(":2: column b_m"), std::string::npos);
  const std::string few = Write("rowflow_csv_few.csv", "a_s\n0\n");
  EXPECT_NE(ErrorOf(few, {"a_s"}, 2).find("1 data rows in the test table, at least 2 needed"), std::string::npos);
  const std::string back = Write("rowflow_csv_back.csv", "a_s\n0\n0.2\n0.1\n");
  const CsvColumns t = ReadCsvColumns(back, {"a_s"}, "the test table");
  try {
    t.RequireIncreasing("a_s");
    ADD_FAILURE() << "a decreasing column was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rowflow_csv_back.csv:4: column a_s: 0.1 does not increase from the previous 0.2"),
              std::string::npos)
        << e.what();
  }
  EXPECT_NE(ErrorOf("/nonexistent/x.csv", {"a_s"}).find("cannot read the test table"), std::string::npos);
}

}  // namespace
}  // namespace rowflow::io
