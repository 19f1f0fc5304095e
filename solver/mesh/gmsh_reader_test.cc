#include "solver/mesh/gmsh_reader.h"

#include <gmsh.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace rowflow {
namespace {

// Curves of the test rectangle; kInterior is a segment inside it, embedded
// in the surface mesh (so its lines are interior edges).
enum Curve { kSouth, kEast, kNorth, kWest, kInterior };

// A rectangle [x0, x1] x [y0, y1] in file units, meshed by Gmsh with a fixed
// number of nodes on each side (so the number of boundary edges per side is
// known: nx - 1 on south and north, ny - 1 on east and west).
struct RectangleMsh {
  double x0 = 0.0, x1 = 3.0, y0 = 0.0, y1 = 2.0;
  int nx = 31, ny = 21;
  // Named 1D physical groups; an empty name makes an unnamed group.
  std::vector<std::pair<std::string, std::vector<Curve>>> curve_groups = {
      {"wall", {kSouth, kEast, kNorth}}, {"open", {kWest}}};
  bool surface_group = true;  // physical surface "water"
  int order = 1;              // 2: 6-node triangles and 3-node lines
  bool binary = false;
  bool recombine = false;     // quadrangles instead of triangles
  bool embed_interior = false;
  double z = 0.0;             // plane of the rectangle, file units
  double tilt_rad = 0.0;      // rotation about the x axis
};

// Test-side Gmsh session, finalized also when an assertion throws.
struct TestGmshSession {
  TestGmshSession() {
    gmsh::initialize(0, nullptr, false);
    gmsh::option::setNumber("General.Terminal", 0);
  }
  ~TestGmshSession() { gmsh::finalize(); }
};

std::string TempPath(const std::string& name) { return ::testing::TempDir() + name; }

std::string WriteMsh(const RectangleMsh& r, const std::string& name) {
  const std::string path = TempPath(name);
  TestGmshSession session;
  gmsh::model::add("rectangle");
  namespace geo = gmsh::model::geo;
  const int p1 = geo::addPoint(r.x0, r.y0, r.z);
  const int p2 = geo::addPoint(r.x1, r.y0, r.z);
  const int p3 = geo::addPoint(r.x1, r.y1, r.z);
  const int p4 = geo::addPoint(r.x0, r.y1, r.z);
  std::map<Curve, int> curve;
  curve[kSouth] = geo::addLine(p1, p2);
  curve[kEast] = geo::addLine(p2, p3);
  curve[kNorth] = geo::addLine(p3, p4);
  curve[kWest] = geo::addLine(p4, p1);
  const int loop =
      geo::addCurveLoop({curve[kSouth], curve[kEast], curve[kNorth], curve[kWest]});
  const int surface = geo::addPlaneSurface({loop});
  if (r.embed_interior) {
    const double xm = 0.5 * (r.x0 + r.x1), ym = 0.5 * (r.y0 + r.y1);
    const double dx = 0.25 * (r.x1 - r.x0);
    curve[kInterior] = geo::addLine(geo::addPoint(xm - dx, ym, r.z), geo::addPoint(xm + dx, ym, r.z));
  }
  if (r.tilt_rad != 0.0) geo::rotate({{2, surface}}, r.x0, r.y0, r.z, 1, 0, 0, r.tilt_rad);
  geo::synchronize();
  if (r.embed_interior) gmsh::model::mesh::embed(1, {curve[kInterior]}, 2, surface);

  for (Curve c : {kSouth, kNorth}) gmsh::model::mesh::setTransfiniteCurve(curve[c], r.nx);
  for (Curve c : {kEast, kWest}) gmsh::model::mesh::setTransfiniteCurve(curve[c], r.ny);
  for (const auto& [group, curves] : r.curve_groups) {
    std::vector<int> tags;
    for (Curve c : curves) tags.push_back(curve.at(c));
    const int tag = gmsh::model::addPhysicalGroup(1, tags);
    if (!group.empty()) gmsh::model::setPhysicalName(1, tag, group);
  }
  if (r.surface_group)
    gmsh::model::setPhysicalName(2, gmsh::model::addPhysicalGroup(2, {surface}), "water");

  gmsh::option::setNumber("Mesh.MeshSizeMax", (r.x1 - r.x0) / (r.nx - 1));
  gmsh::option::setNumber("Mesh.RecombineAll", r.recombine ? 1 : 0);
  gmsh::option::setNumber("Mesh.MshFileVersion", 4.1);
  gmsh::option::setNumber("Mesh.Binary", r.binary ? 1 : 0);
  gmsh::model::mesh::generate(2);
  if (r.order > 1) gmsh::model::mesh::setOrder(r.order);
  gmsh::write(path);
  return path;
}

struct EdgeCounts {
  int wall = 0, open = 0;
};

EdgeCounts CountBoundaryEdges(const Mesh& mesh) {
  EdgeCounts n;
  for (int j = 0; j < mesh.num_edges(); ++j) {
    if (!mesh.is_boundary_edge(j)) continue;
    (mesh.edge_boundary_kind(j) == BoundaryKind::kWall ? n.wall : n.open) += 1;
  }
  return n;
}

// The message of the exception of type E thrown by f; fails when none is.
template <class E, class F>
std::string ThrownMessage(F f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "no exception of the expected type";
  return "";
}

TEST(GmshReader, RectangleAreaAndBoundaryKinds) {
  const RectangleMsh r;
  GmshImportOptions options;
  options.path = WriteMsh(r, "gmsh_reader_rectangle.msh");
  const Mesh mesh = ReadGmshMesh(options);

  EXPECT_NEAR(mesh.total_area_m2(), 6.0, 6.0 * 1e-12);
  const EdgeCounts n = CountBoundaryEdges(mesh);
  EXPECT_EQ(n.wall, 2 * (r.nx - 1) + (r.ny - 1));
  EXPECT_EQ(n.open, r.ny - 1);
  EXPECT_NEAR(mesh.bbox_min().x(), 0.0, 1e-12);
  EXPECT_NEAR(mesh.bbox_max().x(), 3.0, 1e-12);
  EXPECT_NEAR(mesh.bbox_max().y(), 2.0, 1e-12);
  // Open edges are exactly the west side x = 0.
  for (int j = 0; j < mesh.num_edges(); ++j) {
    if (mesh.is_boundary_edge(j) && mesh.edge_boundary_kind(j) == BoundaryKind::kOpen) {
      EXPECT_NEAR(mesh.edge_midpoint(j).x(), 0.0, 1e-12);
    }
  }
  // Compact numbering: every node is a vertex of some triangle.
  for (int v = 0; v < mesh.num_nodes(); ++v) EXPECT_FALSE(mesh.node_cells(v).empty()) << v;
}

TEST(GmshReader, ScaleToMetres) {
  RectangleMsh r;
  r.x1 = 3000.0;  // mm
  r.y1 = 2000.0;
  GmshImportOptions options;
  options.path = WriteMsh(r, "gmsh_reader_mm.msh");
  options.scale_to_m = 1e-3;
  const Mesh mesh = ReadGmshMesh(options);
  EXPECT_NEAR(mesh.total_area_m2(), 6.0, 6.0 * 1e-12);
  EXPECT_NEAR(mesh.bbox_max().x(), 3.0, 1e-12);
  EXPECT_NEAR(mesh.bbox_max().y(), 2.0, 1e-12);
}

TEST(GmshReader, NamesAreCaseInsensitiveAndUngroupedEdgesGetDefaultKind) {
  RectangleMsh r;
  r.curve_groups = {{"WALL", {kSouth}}, {"FarField", {kNorth}}};  // east, west ungrouped
  GmshImportOptions options;
  options.path = WriteMsh(r, "gmsh_reader_default.msh");
  options.default_kind = BoundaryKind::kOpen;
  const EdgeCounts n = CountBoundaryEdges(ReadGmshMesh(options));
  EXPECT_EQ(n.wall, r.nx - 1);
  EXPECT_EQ(n.open, (r.nx - 1) + 2 * (r.ny - 1));
}

TEST(GmshReader, BinarySecondOrderUsesCornerNodes) {
  RectangleMsh r;
  GmshImportOptions options;
  options.path = WriteMsh(r, "gmsh_reader_linear.msh");
  const Mesh linear = ReadGmshMesh(options);
  r.order = 2;
  r.binary = true;
  options.path = WriteMsh(r, "gmsh_reader_quadratic.msh");
  const Mesh quadratic = ReadGmshMesh(options);

  EXPECT_EQ(quadratic.num_cells(), linear.num_cells());
  EXPECT_EQ(quadratic.num_nodes(), linear.num_nodes());  // midside nodes dropped
  EXPECT_NEAR(quadratic.total_area_m2(), 6.0, 6.0 * 1e-12);
  const EdgeCounts n = CountBoundaryEdges(quadratic);
  EXPECT_EQ(n.wall, 2 * (r.nx - 1) + (r.ny - 1));
  EXPECT_EQ(n.open, r.ny - 1);
}

TEST(GmshReader, ConstantNonZeroPlaneIsAccepted) {
  RectangleMsh r;
  r.z = 5.0;
  GmshImportOptions options;
  options.path = WriteMsh(r, "gmsh_reader_z5.msh");
  EXPECT_NEAR(ReadGmshMesh(options).total_area_m2(), 6.0, 6.0 * 1e-12);
}

TEST(GmshReader, MissingFileNamesThePath) {
  GmshImportOptions options;
  options.path = TempPath("gmsh_reader_does_not_exist.msh");
  const std::string msg = ThrownMessage<std::runtime_error>([&] { ReadGmshMesh(options); });
  EXPECT_NE(msg.find(options.path), std::string::npos) << msg;
  EXPECT_NE(msg.find("no such file"), std::string::npos) << msg;
}

TEST(GmshReader, UnparsableFileNamesThePath) {
  GmshImportOptions options;
  options.path = TempPath("gmsh_reader_garbage.msh");
  std::ofstream(options.path) << "this is not a mesh\n";
  const std::string msg = ThrownMessage<std::runtime_error>([&] { ReadGmshMesh(options); });
  EXPECT_NE(msg.find(options.path), std::string::npos) << msg;
}

TEST(GmshReader, UnknownGroupNameIsNamedWithTheAllowedNames) {
  RectangleMsh r;
  r.curve_groups = {{"wall", {kSouth, kEast, kNorth}}, {"beach", {kWest}}};
  GmshImportOptions options;
  options.path = WriteMsh(r, "gmsh_reader_beach.msh");
  const std::string msg = ThrownMessage<std::invalid_argument>([&] { ReadGmshMesh(options); });
  EXPECT_NE(msg.find("\"beach\""), std::string::npos) << msg;
  EXPECT_NE(msg.find(options.path), std::string::npos) << msg;
  EXPECT_NE(msg.find("\"radiation\""), std::string::npos) << msg;
}

TEST(GmshReader, UnnamedGroupIsRejected) {
  RectangleMsh r;
  r.curve_groups = {{"wall", {kSouth, kEast, kNorth}}, {"", {kWest}}};
  GmshImportOptions options;
  options.path = WriteMsh(r, "gmsh_reader_unnamed.msh");
  const std::string msg = ThrownMessage<std::invalid_argument>([&] { ReadGmshMesh(options); });
  EXPECT_NE(msg.find("no name"), std::string::npos) << msg;
}

TEST(GmshReader, InteriorLineIsRejected) {
  RectangleMsh r;
  r.embed_interior = true;
  r.curve_groups = {{"wall", {kSouth, kEast, kNorth, kWest, kInterior}}};
  GmshImportOptions options;
  options.path = WriteMsh(r, "gmsh_reader_interior.msh");
  const std::string msg = ThrownMessage<std::invalid_argument>([&] { ReadGmshMesh(options); });
  EXPECT_NE(msg.find(options.path), std::string::npos) << msg;
  EXPECT_NE(msg.find("not an edge on the boundary"), std::string::npos) << msg;
}

TEST(GmshReader, EdgeInGroupsOfBothKindsIsRejected) {
  RectangleMsh r;
  r.curve_groups = {{"wall", {kSouth, kEast, kNorth, kWest}}, {"open", {kWest}}};
  GmshImportOptions options;
  options.path = WriteMsh(r, "gmsh_reader_both.msh");
  const std::string msg = ThrownMessage<std::invalid_argument>([&] { ReadGmshMesh(options); });
  EXPECT_NE(msg.find("\"wall\" (wall) and \"open\" (open)"), std::string::npos) << msg;
}

TEST(GmshReader, NoTrianglesIsRejected) {
  RectangleMsh r;
  r.surface_group = false;  // with physical curves only, Gmsh saves no triangles
  GmshImportOptions options;
  options.path = WriteMsh(r, "gmsh_reader_no_triangles.msh");
  const std::string msg = ThrownMessage<std::invalid_argument>([&] { ReadGmshMesh(options); });
  EXPECT_NE(msg.find(options.path), std::string::npos) << msg;
  EXPECT_NE(msg.find("no triangles"), std::string::npos) << msg;
}

TEST(GmshReader, QuadranglesAreRejected) {
  RectangleMsh r;
  r.recombine = true;
  GmshImportOptions options;
  options.path = WriteMsh(r, "gmsh_reader_quads.msh");
  const std::string msg = ThrownMessage<std::invalid_argument>([&] { ReadGmshMesh(options); });
  EXPECT_NE(msg.find("unsupported 2D elements"), std::string::npos) << msg;
}

TEST(GmshReader, NonPlanarMeshIsRejected) {
  RectangleMsh r;
  r.tilt_rad = 0.3;
  GmshImportOptions options;
  options.path = WriteMsh(r, "gmsh_reader_tilted.msh");
  const std::string msg = ThrownMessage<std::invalid_argument>([&] { ReadGmshMesh(options); });
  EXPECT_NE(msg.find("not in a plane z = const"), std::string::npos) << msg;
}

TEST(GmshReader, InvalidOptions) {
  GmshImportOptions options;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));  // empty path
  options.path = "x.msh";
  EXPECT_TRUE(options.IsValid(&error)) << error;
  options.scale_to_m = 0.0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("scale_to_m"), std::string::npos) << error;
  EXPECT_THROW(ReadGmshMesh(options), std::invalid_argument);
  options.scale_to_m = 1.0;
  options.open_groups.push_back("Wall");
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("both"), std::string::npos) << error;
}

}  // namespace
}  // namespace rowflow
