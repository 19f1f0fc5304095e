// Importer for triangulations of omega made with Gmsh (.msh format 4.x,
// ASCII or binary), read through the Gmsh C++ API.
//
// What is read:
//   - every 3-node triangle (Gmsh element type 2) and the corner nodes of
//     every 6-node triangle (type 9) in the file; any other 2D element type
//     (quadrangles, higher-order triangles) is an error;
//   - node x, y; z must be the same for all nodes used by triangles (the
//     domain is a plane z = const) and is dropped;
//   - the 2-node lines (type 1) and the corner nodes of 3-node lines (type 8)
//     of every named 1D physical group: each must be an edge on the boundary
//     of the triangulation, and the group name gives its BoundaryKind.
// Nodes not used by any triangle are dropped; the others are numbered
// 0, 1, ... in increasing Gmsh node tag.
//
// Gmsh keeps one global state per process: ReadGmshMesh initializes and
// finalizes it, so it must not be called while the caller itself holds a
// Gmsh session (between gmsh::initialize and gmsh::finalize). Concurrent
// calls to ReadGmshMesh are serialized.
#pragma once

#include <string>
#include <vector>

#include "solver/mesh/mesh.h"

namespace rowflow {

struct GmshImportOptions {
  // The .msh file.
  std::string path;
  // Metres per unit of the file's coordinates (1e-3 for a mesh drawn in mm).
  double scale_to_m = 1.0;
  // Names of the 1D physical groups marking each boundary kind, compared
  // case-insensitively. A 1D group whose name is in neither list is an error;
  // boundary edges in no 1D group get default_kind.
  std::vector<std::string> wall_groups = {"wall"};
  std::vector<std::string> open_groups = {"open", "radiation", "farfield", "inflow", "outflow"};
  BoundaryKind default_kind = BoundaryKind::kWall;

  // False, with *error naming the field, when path is empty, scale_to_m is
  // not a finite positive number, a group name is empty, or a name is listed
  // for both kinds.
  bool IsValid(std::string* error) const;
};

// Reads options.path into a Mesh with coordinates in metres.
// Throws std::invalid_argument for invalid options and for a file whose
// content is not a usable triangulation (no triangles, non-planar nodes,
// unsupported 2D elements, unknown or unnamed 1D physical group, a line that
// is not a boundary edge, two groups of different kinds on one edge, or any
// check of Mesh::Build), and std::runtime_error when the file cannot be read
// or Gmsh cannot parse it. Every message names the file.
Mesh ReadGmshMesh(const GmshImportOptions& options);

}  // namespace rowflow
