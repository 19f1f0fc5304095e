// Evaluation-record lines (optimize/evaluation_record.h, --resume and the
// batch's messages): EvaluationRecord::ParseLine on an in-memory record of
// the analytic problem rosenbrock_disk (2 variables, 1 constraint).
// The first byte selects the mode: odd, the rest of the input is a line
// without its checksum and the harness appends the right one (so the
// fuzzer gets past it); even, the rest is the line as given. An accepted
// line must survive FormatLine and ParseLine unchanged: bit for bit, but
// for NaN payloads (%a writes every NaN as nan) and for a message's CR and
// LF, which FormatLine writes as spaces (abort() otherwise: a finding).
// fuzz-max-len: 4096
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>

#include "optimize/analytic_problems.h"
#include "optimize/evaluation_record.h"
#include "solver/io/checksum.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

bool SameBits(double a, double b) {
  return std::memcmp(&a, &b, sizeof(double)) == 0 || (std::isnan(a) && std::isnan(b));
}

bool SameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (!SameBits(a.data()[i], b.data()[i])) return false;
  return true;
}

std::string AsWritten(std::string message) {
  for (char& c : message)
    if (c == '\r' || c == '\n') c = ' ';
  return message;
}

bool Same(const rowflow::optimize::EvaluationEntry& a, const rowflow::optimize::EvaluationEntry& b) {
  const auto &u = a.values, &v = b.values;
  return a.index == b.index && SameBits(a.x, b.x) && u.ok == v.ok && u.has_gradient == v.has_gradient &&
         u.forward_runs == v.forward_runs && u.adjoint_sweeps == v.adjoint_sweeps &&
         u.tangent_sweeps == v.tangent_sweeps && SameBits(u.wall_time_s, v.wall_time_s) &&
         SameBits(u.objective, v.objective) && SameBits(u.constraints, v.constraints) &&
         SameBits(u.objective_gradient, v.objective_gradient) &&
         SameBits(u.constraint_jacobian, v.constraint_jacobian) && AsWritten(u.message) == v.message;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1 || size > rowflow::fuzz::kMaxInputBytes) return 0;
  using rowflow::optimize::EvaluationRecord;
  static const std::unique_ptr<rowflow::optimize::Problem> problem =
      rowflow::optimize::MakeAnalyticProblem(rowflow::fuzz::kRecordProblem);
  static const EvaluationRecord record("", *problem, rowflow::fuzz::kRecordFingerprint, false);
  std::string line = rowflow::fuzz::Text(data + 1, size - 1);
  if (data[0] & 1) line += "," + rowflow::io::ChecksumHex(line);
  try {
    const rowflow::optimize::EvaluationEntry e = record.ParseLine(line, 3);
    std::string again = record.FormatLine(e);
    again.pop_back();  // the newline
    if (!Same(e, record.ParseLine(again, 3))) std::abort();  // a line read back differently
  } catch (const std::exception&) {
  }
  return 0;
}
