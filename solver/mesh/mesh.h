// Triangulation of the horizontal domain omega (paper section 2, Fig. 1) with
// the geometry the orthogonal-dual (lumped RT0 / P0) discretization needs.
//
// Ownership: a Mesh is immutable after Mesh::Build and shared read-only by
// every component (flow, contact, hull, outputs).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace rowflow {

// What a boundary edge of omega is. Every boundary edge carries one kind.
enum class BoundaryKind {
  kWall,  // impermeable: u . n = 0 (the paper's far field when closed)
  kOpen,  // radiation / Flather: u_n - u_ext_n = sqrt(g / h) (eta - eta_ext)
};

const char* BoundaryKindName(BoundaryKind kind);

class Mesh {
 public:
  // Input of Build: vertices in metres and counter-clockwise (or any
  // orientation: Build reorders to counter-clockwise) triangles.
  struct Boundary {
    std::array<int, 2> nodes;  // an edge on the boundary of omega
    BoundaryKind kind = BoundaryKind::kWall;
  };

  // Builds edges, adjacency and geometry. Boundary edges not listed in
  // `boundary` default to kWall. Throws std::invalid_argument on a
  // degenerate triangle or a non-manifold edge, naming the element.
  static Mesh Build(std::vector<Eigen::Vector2d> nodes_m,
                    std::vector<std::array<int, 3>> cells,
                    const std::vector<Boundary>& boundary);

  int num_nodes() const { return static_cast<int>(nodes_.size()); }
  int num_cells() const { return static_cast<int>(cells_.size()); }
  int num_edges() const { return static_cast<int>(edge_nodes_.size()); }

  const Eigen::Vector2d& node(int n) const { return nodes_[n]; }
  // Vertices of cell i, counter-clockwise.
  const std::array<int, 3>& cell_nodes(int i) const { return cells_[i]; }
  // Edges of cell i; cell_edge(i, a) is opposite to cell_nodes(i)[a].
  int cell_edge(int i, int a) const { return cell_edges_[i][a]; }
  // +1 if the normal of edge cell_edge(i, a) points out of cell i, else -1.
  double cell_edge_sign(int i, int a) const { return cell_edge_signs_[i][a]; }
  // The three neighbours of cell i across cell_edge(i, a); -1 on boundary.
  int cell_neighbour(int i, int a) const;

  double cell_area_m2(int i) const { return cell_area_m2_[i]; }
  const Eigen::Vector2d& cell_circumcentre(int i) const { return cell_circumcentre_[i]; }
  const Eigen::Vector2d& cell_centroid(int i) const { return cell_centroid_[i]; }

  const std::array<int, 2>& edge_nodes(int j) const { return edge_nodes_[j]; }
  // The two cells sharing edge j; edge_cells(j)[1] = -1 on the boundary.
  // The unit normal points from edge_cells(j)[0] to edge_cells(j)[1] (outward
  // on the boundary).
  const std::array<int, 2>& edge_cells(int j) const { return edge_cells_[j]; }
  bool is_boundary_edge(int j) const { return edge_cells_[j][1] < 0; }
  BoundaryKind edge_boundary_kind(int j) const { return edge_kind_[j]; }
  double edge_length_m(int j) const { return edge_length_m_[j]; }
  const Eigen::Vector2d& edge_normal(int j) const { return edge_normal_[j]; }
  const Eigen::Vector2d& edge_midpoint(int j) const { return edge_midpoint_[j]; }
  // Distance between the circumcentres of the two cells along the normal
  // (interior), or from the circumcentre to the edge (boundary), in metres.
  // Signed: negative when the triangulation is not Delaunay there.
  double edge_delta_m(int j) const { return edge_delta_m_[j]; }

  // Cells around node n, and the bounding box of omega.
  const std::vector<int>& node_cells(int n) const { return node_cells_[n]; }
  Eigen::Vector2d bbox_min() const { return bbox_min_; }
  Eigen::Vector2d bbox_max() const { return bbox_max_; }
  double total_area_m2() const;
  // Mean edge length, metres: the nominal spacing of the mesh.
  double mean_edge_length_m() const;

 private:
  std::vector<Eigen::Vector2d> nodes_;
  std::vector<std::array<int, 3>> cells_;
  std::vector<std::array<int, 3>> cell_edges_;
  std::vector<std::array<double, 3>> cell_edge_signs_;
  std::vector<double> cell_area_m2_;
  std::vector<Eigen::Vector2d> cell_circumcentre_, cell_centroid_;
  std::vector<std::array<int, 2>> edge_nodes_, edge_cells_;
  std::vector<BoundaryKind> edge_kind_;
  std::vector<double> edge_length_m_, edge_delta_m_;
  std::vector<Eigen::Vector2d> edge_normal_, edge_midpoint_;
  std::vector<std::vector<int>> node_cells_;
  Eigen::Vector2d bbox_min_, bbox_max_;
};

}  // namespace rowflow
