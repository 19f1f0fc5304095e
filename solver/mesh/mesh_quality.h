// Mesh-quality check for the orthogonal-dual (lumped RT0 / P0) scheme: every
// circumcentre must lie inside (or on the boundary of) its triangle, so that
// the dual edge joining neighbouring circumcentres crosses the primal edge
// and every edge_delta_m is positive.
#pragma once

#include <string>

#include "solver/mesh/mesh.h"

namespace rowflow {

struct MeshQualityReport {
  bool ok = true;
  int worst_cell = -1;             // cell with the smallest margin
  double min_circumcentre_margin = 0;  // min over cells of the smallest barycentric
                                       // coordinate of the circumcentre (>= 0 inside)
  double max_angle_deg = 0;        // largest interior angle
  double min_edge_delta_m = 0;     // smallest circumcentre distance across an edge
  std::string message;             // names the first rejected triangle
};

// Tolerance: a circumcentre counts as inside when its smallest barycentric
// coordinate is >= -tolerance (right triangles have it exactly on an edge).
MeshQualityReport CheckMeshQuality(const Mesh& mesh, double tolerance = 1e-9);

}  // namespace rowflow
