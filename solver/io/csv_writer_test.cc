#include "solver/io/csv_writer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace rowflow::io {
namespace {

namespace fs = std::filesystem;

TEST(CsvTimeSeriesTest, FormatsHeaderAndRows) {
  CsvTimeSeries series({"time_s", "drag_N", "heave_m"});
  series.AddRow({0.0, 12.5, -0.01});
  series.AddRow({0.5, 13.0, 2e-7});
  EXPECT_EQ(series.num_rows(), 2);
  EXPECT_EQ(series.num_columns(), 3);
  EXPECT_EQ(series.Format(), "time_s,drag_N,heave_m\n0,12.5,-0.01\n0.5,13,2e-07\n");
}

TEST(CsvTimeSeriesTest, EmptySeriesIsTheHeader) {
  CsvTimeSeries series({"time_s"});
  EXPECT_EQ(series.num_rows(), 0);
  EXPECT_EQ(series.Format(), "time_s\n");
}

TEST(CsvTimeSeriesTest, ValuesRoundTrip) {
  const std::vector<double> row = {0.1 + 0.2, 1.0 / 3.0, -std::numeric_limits<double>::min(),
                                   std::numeric_limits<double>::max(), 6.02214076e23};
  CsvTimeSeries series({"a", "b", "c", "d", "e"});
  series.AddRow(row);
  const std::string text = series.Format();
  std::istringstream in(text.substr(text.find('\n') + 1));
  std::string cell;
  for (double expected : row) {
    ASSERT_TRUE(std::getline(in, cell, expected == row.back() ? '\n' : ','));
    EXPECT_EQ(std::strtod(cell.c_str(), nullptr), expected) << cell;
  }
}

TEST(CsvTimeSeriesTest, NonFiniteValuesAreWritten) {
  CsvTimeSeries series({"x", "y"});
  series.AddRow({std::nan(""), -std::numeric_limits<double>::infinity()});
  EXPECT_EQ(series.Format(), "x,y\nnan,-inf\n");
}

TEST(CsvTimeSeriesTest, AddRowThrowsNamingBothSizes) {
  CsvTimeSeries series({"time_s", "drag_N", "heave_m"});
  try {
    series.AddRow({1.0, 2.0});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("2 values"), std::string::npos) << what;
    EXPECT_NE(what.find("3 columns"), std::string::npos) << what;
    EXPECT_NE(what.find("time_s, drag_N, heave_m"), std::string::npos) << what;
  }
  EXPECT_THROW(series.AddRow({1, 2, 3, 4}), std::invalid_argument);
  EXPECT_EQ(series.num_rows(), 0);
}

TEST(CsvTimeSeriesTest, RejectsBadColumnNames) {
  EXPECT_THROW(CsvTimeSeries(std::vector<std::string>{}), std::invalid_argument);
  EXPECT_THROW(CsvTimeSeries({"time_s", ""}), std::invalid_argument);
  EXPECT_THROW(CsvTimeSeries({"time_s", "time_s"}), std::invalid_argument);
  EXPECT_THROW(CsvTimeSeries({"a,b"}), std::invalid_argument);
  EXPECT_THROW(CsvTimeSeries({"a\"b"}), std::invalid_argument);
  EXPECT_THROW(CsvTimeSeries({"a\nb"}), std::invalid_argument);
}

TEST(CsvTimeSeriesTest, WriteAtomicallyWritesFormat) {
  const fs::path dir =
      fs::temp_directory_path() / ("rowflow_csv_writer_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path path = dir / "forces.csv";

  CsvTimeSeries series({"time_s", "drag_N"});
  series.AddRow({0.0, 1.0});
  series.WriteAtomically(path);
  series.AddRow({0.1, 1.25});
  series.WriteAtomically(path);

  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), series.Format());
  EXPECT_EQ(text.str(), "time_s,drag_N\n0,1\n0.1,1.25\n");
  int files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1);
  fs::remove_all(dir);

  EXPECT_THROW(series.WriteAtomically(dir / "gone" / "forces.csv"), std::runtime_error);
}

}  // namespace
}  // namespace rowflow::io
