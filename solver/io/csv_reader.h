// Numeric CSV tables read by column name, for the measured inputs users
// bring (boat tracks, wave-gauge series): one header row naming the
// columns, then one row of finite numbers per sample. Blank lines and lines
// starting with '#' are skipped; columns beyond the required ones are
// ignored, in any order.
//
// Every error is std::invalid_argument naming the file, the line and the
// column ("track.csv:7: column heave_m: \"x\" is not a finite number").
//
// Ownership: a value type holding copies of the columns.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace rowflow::io {

struct CsvColumns {
  std::string path;
  std::vector<std::string> names;             // the required columns, in the order asked
  std::vector<std::vector<double>> columns;   // one per name, one value per row
  std::vector<int> line_of_row;               // the file's line number of each row (1-based)

  int num_rows() const { return static_cast<int>(line_of_row.size()); }
  // The column called `name` (throws std::invalid_argument if not read).
  const std::vector<double>& operator[](const std::string& name) const;
  // Throws, naming the file, line and column, unless `name` increases
  // strictly from row to row.
  void RequireIncreasing(const std::string& name) const;
};

// A CSV line's pieces: `s` without leading and trailing blanks (space,
// tab, CR), and the comma-separated fields of `line`, each trimmed (views
// into it).
std::string_view TrimCsvField(std::string_view s);
std::vector<std::string_view> SplitCsvLine(std::string_view line);

// Reads `required` columns of `path`; `what` names the file's role in
// errors ("the boat track"). At least min_rows rows. In the columns named in
// `may_be_missing` an empty field, "nan" or "NaN" is no value (read as NaN);
// infinities are refused there too.
CsvColumns ReadCsvColumns(const std::string& path, const std::vector<std::string>& required,
                          const std::string& what, int min_rows = 1,
                          const std::vector<std::string>& may_be_missing = {});

}  // namespace rowflow::io
