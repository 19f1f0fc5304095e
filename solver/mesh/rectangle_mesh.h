// Built-in mesh generator: a rectangle triangulated with near-equilateral
// triangles (rows of an equilateral lattice, half-triangles closing the
// west and east sides), optionally graded toward a refinement box.
#pragma once

#include <string>

#include "solver/mesh/mesh.h"

namespace rowflow {

struct RectangleMeshOptions {
  // Extent of omega, metres. Defaults: the paper's 15 m square basin
  // (section 4.1), centred on the origin.
  double x_min_m = -7.5, x_max_m = 7.5;
  double y_min_m = -7.5, y_max_m = 7.5;
  // Target edge length away from the refinement box, metres.
  double spacing_m = 0.25;
  // Optional refinement box (used when refine_spacing_m > 0): edge length
  // refine_spacing_m inside [refine_x_min_m, refine_x_max_m] x [...], growing
  // smoothly to spacing_m over grading_length_m. The grading is separable
  // (x and y independently), so spacing_m / refine_spacing_m is limited to
  // 1.7: beyond that the corner triangles become obtuse (their circumcentre
  // leaves the triangle) and the quality check rejects them.
  double refine_spacing_m = 0.0;
  double refine_x_min_m = -4.0, refine_x_max_m = 4.0;
  double refine_y_min_m = -1.0, refine_y_max_m = 1.0;
  double grading_length_m = 2.0;
  // Boundary kind of each side.
  BoundaryKind west = BoundaryKind::kWall, east = BoundaryKind::kWall;
  BoundaryKind south = BoundaryKind::kWall, north = BoundaryKind::kWall;

  bool IsValid(std::string* error) const;
};

Mesh MakeRectangleMesh(const RectangleMeshOptions& options);

// The number of triangles MakeRectangleMesh makes from valid `options`,
// without making them (what memory estimates need before the mesh exists).
long long RectangleMeshTriangleCount(const RectangleMeshOptions& options);

}  // namespace rowflow
