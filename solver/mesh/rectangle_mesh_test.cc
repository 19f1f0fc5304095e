#include "solver/mesh/rectangle_mesh.h"

#include <gtest/gtest.h>

#include "solver/mesh/mesh_quality.h"

namespace rowflow {
namespace {

TEST(RectangleMesh, CoversTheRectangleWithAcuteOrRightTriangles) {
  RectangleMeshOptions o;
  o.x_min_m = 0;
  o.x_max_m = 3;
  o.y_min_m = -1;
  o.y_max_m = 1;
  o.spacing_m = 0.2;
  const Mesh m = MakeRectangleMesh(o);
  EXPECT_NEAR(m.total_area_m2(), 6.0, 1e-12);
  const MeshQualityReport q = CheckMeshQuality(m);
  EXPECT_TRUE(q.ok) << q.message;
  EXPECT_LE(q.max_angle_deg, 90.0 + 1e-6);
  EXPECT_GT(q.min_edge_delta_m, 0.0);
  // Euler characteristic of a disc: V - E + F = 1.
  EXPECT_EQ(m.num_nodes() - m.num_edges() + m.num_cells(), 1);
}

TEST(RectangleMesh, GradedMeshPassesTheQualityCheck) {
  RectangleMeshOptions o;
  o.spacing_m = 0.5;
  o.refine_spacing_m = 0.3;
  const Mesh m = MakeRectangleMesh(o);
  EXPECT_NEAR(m.total_area_m2(), 225.0, 1e-9);
  const MeshQualityReport q = CheckMeshQuality(m);
  EXPECT_TRUE(q.ok) << q.message;
  // Finer inside the box than outside.
  double inside = 1e9, outside = 0;
  for (int j = 0; j < m.num_edges(); ++j) {
    const auto& p = m.edge_midpoint(j);
    if (std::abs(p.x()) < 1 && std::abs(p.y()) < 0.5) inside = std::min(inside, m.edge_length_m(j));
    if (std::abs(p.x()) > 7 && std::abs(p.y()) > 7) outside = std::max(outside, m.edge_length_m(j));
  }
  EXPECT_LT(inside, 0.35);
  EXPECT_GT(outside, 0.45);
}

TEST(RectangleMesh, TriangleCountIsTheMeshsOwnWithoutMakingIt) {
  RectangleMeshOptions uniform;
  uniform.spacing_m = 0.7;
  RectangleMeshOptions graded;
  graded.spacing_m = 0.5;
  graded.refine_spacing_m = 0.3;
  RectangleMeshOptions strip;
  strip.x_min_m = 0;
  strip.x_max_m = 40;
  strip.y_min_m = -2;
  strip.y_max_m = 3;
  strip.spacing_m = 0.45;
  for (const RectangleMeshOptions& o : {uniform, graded, strip})
    EXPECT_EQ(RectangleMeshTriangleCount(o), MakeRectangleMesh(o).num_cells());
}

TEST(RectangleMesh, BoundaryKindsFollowTheSides) {
  RectangleMeshOptions o;
  o.spacing_m = 1.0;
  o.west = BoundaryKind::kOpen;
  const Mesh m = MakeRectangleMesh(o);
  for (int j = 0; j < m.num_edges(); ++j) {
    if (!m.is_boundary_edge(j)) continue;
    const bool west = std::abs(m.edge_midpoint(j).x() - o.x_min_m) < 1e-12;
    EXPECT_EQ(m.edge_boundary_kind(j), west ? BoundaryKind::kOpen : BoundaryKind::kWall);
    // Boundary normals point outward.
    EXPECT_GT(m.edge_normal(j).dot(m.edge_midpoint(j)), 0.0);
  }
}

TEST(RectangleMesh, RejectsBadOptionsNamingTheKey) {
  RectangleMeshOptions o;
  o.spacing_m = -1;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("mesh.spacing_m = -1"), std::string::npos) << error;
}

TEST(MeshQuality, RejectsAnObtuseTriangleNamingIt) {
  const Mesh m = Mesh::Build({{0, 0}, {1, 0}, {0.5, 0.1}, {0.5, -1}}, {{0, 1, 2}, {0, 3, 1}}, {});
  const MeshQualityReport q = CheckMeshQuality(m);
  EXPECT_FALSE(q.ok);
  EXPECT_NE(q.message.find("triangle 0"), std::string::npos) << q.message;
}

}  // namespace
}  // namespace rowflow
