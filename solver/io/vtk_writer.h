// VTK XML output of the free surface on the triangulation of omega, for
// ParaView: one .vtu per frame (UnstructuredGrid, ASCII) and a .pvd
// collection that ties the frames to their simulated times.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "solver/mesh/mesh.h"

namespace rowflow::io {

// A scalar per triangle, in Mesh cell order. The unit belongs in the name
// (e.g. "eta_m", "depth_m").
struct CellField {
  std::string name;
  std::vector<double> values;
};

// A horizontal vector per triangle, in Mesh cell order, written as a
// 3-component VTK vector with z = 0 (e.g. "velocity_m_per_s").
struct CellVectorField {
  std::string name;
  std::vector<Eigen::Vector2d> values;
};

// The .vtu document of `mesh` with the given cell data. Points are the mesh
// nodes at height z_offset_m (metres), cells are VTK_TRIANGLE in
// Mesh::cell_nodes order. Doubles are printed in shortest round-trip form;
// non-finite values print as "nan" / "inf".
// Throws std::invalid_argument, naming the field and both sizes, if a field
// does not have exactly mesh.num_cells() values; also if a name is empty or
// used by two fields (ParaView would show only one of them).
std::string FormatVtu(const Mesh& mesh, const std::vector<CellField>& scalars,
                      const std::vector<CellVectorField>& vectors, double z_offset_m = 0.0);

// The .pvd index of a time series of .vtu frames. Owns only the list of
// (time, file name) entries; the .vtu files are written by the caller.
// Typical use: after writing each frame, Add() it and Write(), so the .pvd on
// disk is always complete and lists every frame written so far.
class PvdCollection {
 public:
  explicit PvdCollection(std::filesystem::path pvd_path);

  // Appends a frame: its simulated time in seconds and the .vtu file name
  // relative to the directory of the .pvd. Throws std::invalid_argument if
  // time_s is not finite.
  void Add(double time_s, const std::string& vtu_file_name_relative);

  // The .pvd document listing every frame added so far, in insertion order.
  std::string Format() const;
  // Replaces the .pvd file with Format() via WriteFileAtomically.
  void Write() const;

  const std::filesystem::path& pvd_path() const { return pvd_path_; }
  int num_frames() const { return static_cast<int>(frames_.size()); }

 private:
  std::filesystem::path pvd_path_;
  std::vector<std::pair<double, std::string>> frames_;  // (time_s, relative .vtu)
};

}  // namespace rowflow::io
