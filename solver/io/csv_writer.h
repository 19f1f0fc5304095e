// Time series output as CSV (one header line, one line per sample), for
// plotting scripts and regression comparisons.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace rowflow::io {

// An in-memory table of samples; owns its rows until written. Column names
// carry their units ("time_s", "drag_N", "heave_m").
class CsvTimeSeries {
 public:
  // Throws std::invalid_argument if there are no columns, a name is empty or
  // repeated, or a name contains a comma, double quote, CR or LF (names are
  // written unquoted).
  explicit CsvTimeSeries(std::vector<std::string> column_names);

  // Appends one sample, one value per column in column order. Throws
  // std::invalid_argument, naming both sizes, if the length differs.
  void AddRow(const std::vector<double>& values);

  // Header and rows, comma-separated, '\n'-terminated lines. Doubles are in
  // shortest round-trip form; non-finite values print as "nan" / "inf".
  std::string Format() const;
  // Replaces `path` with Format() via WriteFileAtomically.
  void WriteAtomically(const std::filesystem::path& path) const;

  const std::vector<std::string>& column_names() const { return column_names_; }
  int num_columns() const { return static_cast<int>(column_names_.size()); }
  int num_rows() const {
    return column_names_.empty() ? 0 : static_cast<int>(values_.size() / column_names_.size());
  }

 private:
  std::vector<std::string> column_names_;
  std::vector<double> values_;  // row-major, num_rows() x num_columns()
};

}  // namespace rowflow::io
