#include "solver/mesh/mesh.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <stdexcept>

namespace rowflow {

const char* BoundaryKindName(BoundaryKind kind) {
  switch (kind) {
    case BoundaryKind::kWall: return "wall";
    case BoundaryKind::kOpen: return "open";
  }
  return "unknown";
}

namespace {

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

Eigen::Vector2d Circumcentre(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                             const Eigen::Vector2d& c) {
  const Eigen::Vector2d ab = b - a, ac = c - a;
  const double d = 2.0 * Cross(ab, ac);
  const double ab2 = ab.squaredNorm(), ac2 = ac.squaredNorm();
  return a + Eigen::Vector2d(ac.y() * ab2 - ab.y() * ac2,
                             ab.x() * ac2 - ac.x() * ab2) / d;
}

}  // namespace

int Mesh::cell_neighbour(int i, int a) const {
  const auto& c = edge_cells_[cell_edges_[i][a]];
  return c[0] == i ? c[1] : c[0];
}

double Mesh::total_area_m2() const {
  double s = 0.0;
  for (double a : cell_area_m2_) s += a;
  return s;
}

double Mesh::mean_edge_length_m() const {
  double s = 0.0;
  for (double l : edge_length_m_) s += l;
  return edge_length_m_.empty() ? 0.0 : s / edge_length_m_.size();
}

Mesh Mesh::Build(std::vector<Eigen::Vector2d> nodes_m,
                 std::vector<std::array<int, 3>> cells,
                 const std::vector<Boundary>& boundary) {
  Mesh m;
  m.nodes_ = std::move(nodes_m);
  m.cells_ = std::move(cells);
  const int nc = m.num_cells();
  const int nn = m.num_nodes();
  if (nc == 0) throw std::invalid_argument("mesh: no triangles");

  m.cell_area_m2_.resize(nc);
  m.cell_circumcentre_.resize(nc);
  m.cell_centroid_.resize(nc);
  for (int i = 0; i < nc; ++i) {
    auto& t = m.cells_[i];
    for (int v : t) {
      if (v < 0 || v >= nn)
        throw std::invalid_argument(
            fmt::format("mesh: triangle {} references node {} (have {})", i, v, nn));
    }
    double area2 = Cross(m.nodes_[t[1]] - m.nodes_[t[0]], m.nodes_[t[2]] - m.nodes_[t[0]]);
    if (area2 < 0) {
      std::swap(t[1], t[2]);
      area2 = -area2;
    }
    const Eigen::Vector2d& a = m.nodes_[t[0]];
    const Eigen::Vector2d& b = m.nodes_[t[1]];
    const Eigen::Vector2d& c = m.nodes_[t[2]];
    const double scale2 = std::max({(b - a).squaredNorm(), (c - a).squaredNorm(),
                                    (c - b).squaredNorm()});
    if (!(area2 > 1e-12 * scale2))
      throw std::invalid_argument(fmt::format(
          "mesh: triangle {} at ({:.6g}, {:.6g}) m is degenerate (area {:.3g} m^2)", i,
          (a.x() + b.x() + c.x()) / 3, (a.y() + b.y() + c.y()) / 3, 0.5 * area2));
    m.cell_area_m2_[i] = 0.5 * area2;
    m.cell_circumcentre_[i] = Circumcentre(a, b, c);
    m.cell_centroid_[i] = (a + b + c) / 3.0;
  }

  // Edges: key (min node, max node).
  std::map<std::pair<int, int>, int> edge_of;
  m.cell_edges_.resize(nc);
  m.cell_edge_signs_.resize(nc);
  for (int i = 0; i < nc; ++i) {
    const auto& t = m.cells_[i];
    for (int a = 0; a < 3; ++a) {
      const int p = t[(a + 1) % 3], q = t[(a + 2) % 3];
      const auto key = std::minmax(p, q);
      auto it = edge_of.find(key);
      if (it == edge_of.end()) {
        const int j = static_cast<int>(m.edge_nodes_.size());
        edge_of.emplace(key, j);
        m.edge_nodes_.push_back({p, q});
        m.edge_cells_.push_back({i, -1});
        m.cell_edges_[i][a] = j;
        m.cell_edge_signs_[i][a] = 1.0;
      } else {
        const int j = it->second;
        if (m.edge_cells_[j][1] >= 0)
          throw std::invalid_argument(fmt::format(
              "mesh: edge ({}, {}) is shared by more than two triangles ({}, {}, {})", p, q,
              m.edge_cells_[j][0], m.edge_cells_[j][1], i));
        m.edge_cells_[j][1] = i;
        m.cell_edges_[i][a] = j;
        m.cell_edge_signs_[i][a] = -1.0;
      }
    }
  }

  const int ne = m.num_edges();
  m.edge_kind_.assign(ne, BoundaryKind::kWall);
  for (const auto& b : boundary) {
    auto it = edge_of.find(std::minmax(b.nodes[0], b.nodes[1]));
    if (it == edge_of.end() || m.edge_cells_[it->second][1] >= 0)
      throw std::invalid_argument(fmt::format(
          "mesh: boundary edge ({}, {}) is not an edge on the boundary of the mesh",
          b.nodes[0], b.nodes[1]));
    m.edge_kind_[it->second] = b.kind;
  }

  m.edge_length_m_.resize(ne);
  m.edge_normal_.resize(ne);
  m.edge_midpoint_.resize(ne);
  m.edge_delta_m_.resize(ne);
  for (int j = 0; j < ne; ++j) {
    const Eigen::Vector2d& p = m.nodes_[m.edge_nodes_[j][0]];
    const Eigen::Vector2d& q = m.nodes_[m.edge_nodes_[j][1]];
    const Eigen::Vector2d t = q - p;
    m.edge_length_m_[j] = t.norm();
    m.edge_midpoint_[j] = 0.5 * (p + q);
    Eigen::Vector2d n(t.y(), -t.x());
    n /= n.norm();
    // Orient from cell 0 outward: away from cell 0's centroid.
    const int l = m.edge_cells_[j][0];
    if (n.dot(m.edge_midpoint_[j] - m.cell_centroid_[l]) < 0) n = -n;
    m.edge_normal_[j] = n;
    const int r = m.edge_cells_[j][1];
    const Eigen::Vector2d far = r >= 0 ? m.cell_circumcentre_[r] : m.edge_midpoint_[j];
    m.edge_delta_m_[j] = n.dot(far - m.cell_circumcentre_[l]);
  }
  // The sign convention of cell_edge_signs_ is "normal points out of the cell",
  // which holds by construction (normal oriented out of edge_cells[0]).

  m.node_cells_.assign(nn, {});
  for (int i = 0; i < nc; ++i)
    for (int v : m.cells_[i]) m.node_cells_[v].push_back(i);

  m.bbox_min_ = m.nodes_[0];
  m.bbox_max_ = m.nodes_[0];
  for (const auto& p : m.nodes_) {
    m.bbox_min_ = m.bbox_min_.cwiseMin(p);
    m.bbox_max_ = m.bbox_max_.cwiseMax(p);
  }
  return m;
}

}  // namespace rowflow
