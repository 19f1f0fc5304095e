#include "solver/model/case_memory.h"

#include <fmt/format.h>

#include "solver/io/memory_use.h"

namespace rowflow {

double EstimateFlowCaseBytes(double triangles, const CaseConfig& config) {
  double per_triangle = kBytesPerTriangle * (1.0 + 0.05 * (config.flow.num_layers - 1));
  if (config.flow.pressure == "nonhydrostatic") per_triangle *= 1.65;
  return triangles * per_triangle;
}

void CheckFlowCaseMemory(double triangles, const CaseConfig& config) {
  const MeshConfig& m = config.mesh;
  const std::string keys =
      m.source == "gmsh"
          ? fmt::format("mesh.file = {}", m.gmsh.path)
          : m.rectangle.refine_spacing_m > 0
                ? fmt::format("mesh.spacing_m = {}, mesh.refine_spacing_m = {}", m.rectangle.spacing_m,
                              m.rectangle.refine_spacing_m)
                : fmt::format("mesh.spacing_m = {}", m.rectangle.spacing_m);
  io::CheckMemoryFits(EstimateFlowCaseBytes(triangles, config),
                      fmt::format("{}: the flow solver's {:.0f} triangles ({} layer(s), {} pressure)", keys,
                                  triangles, config.flow.num_layers, config.flow.pressure));
}

}  // namespace rowflow
