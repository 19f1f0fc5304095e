#include "solver/io/csv_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string_view>

namespace rowflow::io {
std::string_view TrimCsvField(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r") - first + 1);
}

std::vector<std::string_view> SplitCsvLine(std::string_view line) {
  std::vector<std::string_view> fields;
  for (size_t start = 0;;) {
    const size_t comma = line.find(',', start);
    fields.push_back(TrimCsvField(line.substr(start, comma - start)));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

const std::vector<double>& CsvColumns::operator[](const std::string& name) const {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw std::invalid_argument(fmt::format("{}: column {} was not read", path, name));
  return columns[it - names.begin()];
}

void CsvColumns::RequireIncreasing(const std::string& name) const {
  const std::vector<double>& c = (*this)[name];
  for (size_t r = 1; r < c.size(); ++r)
    if (!(c[r] > c[r - 1]))
      throw std::invalid_argument(fmt::format("{}:{}: column {}: {} does not increase from the previous {}", path,
                                              line_of_row[r], name, c[r], c[r - 1]));
}

CsvColumns ReadCsvColumns(const std::string& path, const std::vector<std::string>& required,
                          const std::string& what, int min_rows, const std::vector<std::string>& may_be_missing) {
  std::vector<bool> missing_ok(required.size(), false);
  for (size_t j = 0; j < required.size(); ++j)
    missing_ok[j] = std::find(may_be_missing.begin(), may_be_missing.end(), required[j]) != may_be_missing.end();
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(fmt::format("{}: cannot read {}", path, what));
  CsvColumns t;
  t.path = path;
  t.names = required;
  t.columns.resize(required.size());
  std::vector<size_t> field_of_column;
  std::string line;
  for (int line_number = 1; std::getline(in, line); ++line_number) {
    const std::string_view text = TrimCsvField(line);
    if (text.empty() || text.front() == '#') continue;
    const std::vector<std::string_view> fields = SplitCsvLine(text);
    if (field_of_column.empty()) {
      for (const std::string& name : required) {
        const auto found = std::find(fields.begin(), fields.end(), name);
        if (found == fields.end())
          throw std::invalid_argument(
              fmt::format("{}:{}: column {}: missing in the header of {}", path, line_number, name, what));
        if (std::find(found + 1, fields.end(), name) != fields.end())
          throw std::invalid_argument(fmt::format("{}:{}: column {}: repeated in the header", path, line_number, name));
        field_of_column.push_back(found - fields.begin());
      }
      continue;
    }
    for (size_t j = 0; j < required.size(); ++j) {
      const auto where = [&] { return fmt::format("{}:{}: column {}", path, line_number, required[j]); };
      if (field_of_column[j] >= fields.size()) throw std::invalid_argument(where() + ": no value");
      const std::string_view field = fields[field_of_column[j]];
      if (missing_ok[j] && (field.empty() || field == "nan" || field == "NaN")) {
        t.columns[j].push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      double value = 0;
      const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), value);
      if (error != std::errc() || end != field.data() + field.size() || !std::isfinite(value))
        throw std::invalid_argument(fmt::format("{}: \"{}\" is not a finite number", where(), field));
      t.columns[j].push_back(value);
    }
    t.line_of_row.push_back(line_number);
  }
  if (field_of_column.empty()) throw std::invalid_argument(fmt::format("{}: no header row in {}", path, what));
  if (t.num_rows() < min_rows)
    throw std::invalid_argument(fmt::format("{}: {} data rows in {}, at least {} needed", path, t.num_rows(), what,
                                            min_rows));
  return t;
}

}  // namespace rowflow::io
