#include "solver/io/csv_writer.h"

#include <fmt/format.h>

#include <iterator>
#include <set>
#include <stdexcept>

#include "solver/io/atomic_file.h"

namespace rowflow::io {

CsvTimeSeries::CsvTimeSeries(std::vector<std::string> column_names)
    : column_names_(std::move(column_names)) {
  if (column_names_.empty())
    throw std::invalid_argument("CsvTimeSeries: no columns");
  std::set<std::string> seen;
  for (std::size_t c = 0; c < column_names_.size(); ++c) {
    const std::string& name = column_names_[c];
    if (name.empty())
      throw std::invalid_argument(fmt::format("CsvTimeSeries: column {} has an empty name", c));
    if (name.find_first_of(",\"\r\n") != std::string::npos)
      throw std::invalid_argument(fmt::format(
          "CsvTimeSeries: column name '{}' contains a comma, quote or line break", name));
    if (!seen.insert(name).second)
      throw std::invalid_argument(
          fmt::format("CsvTimeSeries: column name '{}' appears more than once", name));
  }
}

void CsvTimeSeries::AddRow(const std::vector<double>& values) {
  if (values.size() != column_names_.size())
    throw std::invalid_argument(fmt::format(
        "CsvTimeSeries::AddRow: row has {} values but there are {} columns ({})",
        values.size(), column_names_.size(), fmt::join(column_names_, ", ")));
  values_.insert(values_.end(), values.begin(), values.end());
}

std::string CsvTimeSeries::Format() const {
  fmt::memory_buffer out;
  auto it = std::back_inserter(out);
  fmt::format_to(it, "{}\n", fmt::join(column_names_, ","));
  const std::size_t nc = column_names_.size();
  for (std::size_t start = 0; start < values_.size(); start += nc) {
    for (std::size_t c = 0; c < nc; ++c)
      fmt::format_to(it, "{}{}", c == 0 ? "" : ",", values_[start + c]);
    fmt::format_to(it, "\n");
  }
  return fmt::to_string(out);
}

void CsvTimeSeries::WriteAtomically(const std::filesystem::path& path) const {
  WriteFileAtomically(path, Format());
}

}  // namespace rowflow::io
