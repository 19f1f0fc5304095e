// The generic CSV reader by column name (solver/io/csv_reader.h):
// ReadCsvColumns on the bytes as a file (written to a per-process scratch
// directory), asking for two columns, then the strictly-increasing check
// and the column lookup the specific readers use; and the line splitter on
// the bytes directly.
// fuzz-max-len: 16384
#include <exception>

#include "solver/io/csv_reader.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > rowflow::fuzz::kMaxInputBytes) return 0;
  const std::string text = rowflow::fuzz::Text(data, size);
  volatile size_t sink = 0;
  for (const std::string_view field : rowflow::io::SplitCsvLine(text)) sink = sink + field.size();
  const std::string path = rowflow::fuzz::Scratch("csv_columns").Write("table.csv", text);
  try {
    const rowflow::io::CsvColumns t = rowflow::io::ReadCsvColumns(path, {"time_s", "value"}, "the table", 1);
    t.RequireIncreasing("time_s");
    sink = sink + t["value"].size();
  } catch (const std::exception&) {
  }
  return 0;
}
