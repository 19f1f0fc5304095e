// Hull offset tables (solver/hull/offset_table_hull.h, hull.offsets_csv):
// OffsetTableHull::FromCsv on the bytes as a file (written to a per-process
// scratch directory), then the depth over the footprint.
// fuzz-max-len: 8192
#include <Eigen/Core>
#include <exception>

#include "solver/hull/offset_table_hull.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > rowflow::fuzz::kMaxInputBytes) return 0;
  const std::string path = rowflow::fuzz::Scratch("offset_table").Write("offsets.csv", data, size);
  try {
    const rowflow::OffsetTableHull hull = rowflow::OffsetTableHull::FromCsv(path);
    const Eigen::Vector2d lo = hull.footprint_min_m(), hi = hull.footprint_max_m();
    volatile double sum = hull.max_depth_m();
    Eigen::Vector2d gradient;
    for (const double f : {-0.1, 0.0, 0.3, 0.5, 0.9, 1.0, 1.2})
      sum = sum + hull.Depth(lo.x() + f * (hi.x() - lo.x()), 0.5 * f * hi.y(), &gradient);
  } catch (const std::exception&) {
  }
  return 0;
}
