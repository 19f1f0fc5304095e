// Whole evaluation records as --resume and the batch read them
// (optimize/evaluation_record.h): EvaluationRecord::ReadOnly on the input
// written to history.csv in a per-process scratch directory, for the
// analytic problem rosenbrock_disk and fuzz_support.h's fingerprint. The
// first byte selects the mode: odd, every line from the third on is
// re-signed (the harness replaces what follows its last comma by the
// line's checksum, or appends one, so that the fuzzer gets past the
// checksums); even, the rest of the input is the file as given.
// fuzz-max-len: 16384
#include <exception>
#include <memory>

#include "optimize/analytic_problems.h"
#include "optimize/evaluation_record.h"
#include "solver/io/checksum.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

std::string Resign(const std::string& text) {
  std::string out;
  size_t pos = 0;
  for (int line_number = 1; pos < text.size(); ++line_number) {
    const size_t nl = text.find('\n', pos);
    const size_t end = nl == std::string::npos ? text.size() : nl;
    std::string line = text.substr(pos, end - pos);
    if (line_number >= 3) {
      const size_t comma = line.rfind(',');
      if (comma != std::string::npos) line.resize(comma);
      line += "," + rowflow::io::ChecksumHex(line);
    }
    out += line;
    if (nl == std::string::npos) break;
    out += '\n';
    pos = nl + 1;
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1 || size > rowflow::fuzz::kMaxInputBytes) return 0;
  static const std::unique_ptr<rowflow::optimize::Problem> problem =
      rowflow::optimize::MakeAnalyticProblem(rowflow::fuzz::kRecordProblem);
  std::string text = rowflow::fuzz::Text(data + 1, size - 1);
  if (data[0] & 1) text = Resign(text);
  const std::string path = rowflow::fuzz::Scratch("evaluation_file").Write("history.csv", text);
  try {
    const auto record =
        rowflow::optimize::EvaluationRecord::ReadOnly(path, *problem, rowflow::fuzz::kRecordFingerprint);
    for (const auto* e : record->entries()) record->Find(e->x, false);
  } catch (const std::exception&) {
  }
  return 0;
}
