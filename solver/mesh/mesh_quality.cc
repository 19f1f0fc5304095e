#include "solver/mesh/mesh_quality.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace rowflow {

MeshQualityReport CheckMeshQuality(const Mesh& mesh, double tolerance) {
  MeshQualityReport r;
  r.min_circumcentre_margin = std::numeric_limits<double>::infinity();
  r.min_edge_delta_m = std::numeric_limits<double>::infinity();
  for (int i = 0; i < mesh.num_cells(); ++i) {
    const auto& t = mesh.cell_nodes(i);
    const Eigen::Vector2d& a = mesh.node(t[0]);
    const Eigen::Vector2d& b = mesh.node(t[1]);
    const Eigen::Vector2d& c = mesh.node(t[2]);
    const Eigen::Vector2d& p = mesh.cell_circumcentre(i);
    const double area2 = 2.0 * mesh.cell_area_m2(i);
    auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
      return u.x() * v.y() - u.y() * v.x();
    };
    const double la = cross(b - p, c - p) / area2;
    const double lb = cross(c - p, a - p) / area2;
    const double lc = 1.0 - la - lb;
    const double margin = std::min({la, lb, lc});
    const Eigen::Vector2d pts[3] = {a, b, c};
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2d u = pts[(k + 1) % 3] - pts[k], v = pts[(k + 2) % 3] - pts[k];
      const double ang = std::acos(std::clamp(u.dot(v) / (u.norm() * v.norm()), -1.0, 1.0));
      r.max_angle_deg = std::max(r.max_angle_deg, ang * 180.0 / M_PI);
    }
    if (margin < r.min_circumcentre_margin) {
      r.min_circumcentre_margin = margin;
      r.worst_cell = i;
    }
    if (margin < -tolerance && r.ok) {
      r.ok = false;
      const Eigen::Vector2d g = mesh.cell_centroid(i);
      r.message = fmt::format(
          "mesh quality: triangle {} with vertices ({:.6g}, {:.6g}), ({:.6g}, {:.6g}), "
          "({:.6g}, {:.6g}) m (centroid ({:.6g}, {:.6g})) has its circumcentre outside "
          "(barycentric margin {:.3g}); the orthogonal-dual scheme needs non-obtuse triangles",
          i, a.x(), a.y(), b.x(), b.y(), c.x(), c.y(), g.x(), g.y(), margin);
    }
  }
  for (int j = 0; j < mesh.num_edges(); ++j)
    r.min_edge_delta_m = std::min(r.min_edge_delta_m, mesh.edge_delta_m(j));
  if (r.ok && !(r.min_edge_delta_m > 0)) {
    r.ok = false;
    r.message = fmt::format("mesh quality: an edge has circumcentre distance {:.3g} m <= 0",
                            r.min_edge_delta_m);
  }
  return r;
}

}  // namespace rowflow
