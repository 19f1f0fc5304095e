#include "solver/mesh/gmsh_reader.h"

#include <fmt/format.h>
#include <gmsh.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <stdexcept>
#include <unordered_map>
#include <utility>

namespace rowflow {

namespace {

// Gmsh element types (see the $Elements section of the .msh 4 format).
constexpr int kGmshLine2 = 1;      // 2-node line
constexpr int kGmshTriangle3 = 2;  // 3-node triangle
constexpr int kGmshLine3 = 8;      // 3-node line: 2 corners, then the midpoint
constexpr int kGmshTriangle6 = 9;  // 6-node triangle: 3 corners, then 3 midpoints

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool Contains(const std::vector<std::string>& lowered_names, const std::string& lowered) {
  return std::find(lowered_names.begin(), lowered_names.end(), lowered) != lowered_names.end();
}

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out.empty() ? "(none)" : out;
}

std::string QuotedList(const std::vector<std::string>& names) {
  std::vector<std::string> quoted;
  for (const auto& n : names) quoted.push_back("\"" + n + "\"");
  return Join(quoted);
}

// Gmsh has one global state per process; this serializes ReadGmshMesh calls.
std::mutex& GmshMutex() {
  static std::mutex mutex;
  return mutex;
}

// One Gmsh session, silent (no terminal output) and without the user's
// gmshrc; finalized also when an exception leaves the scope.
class GmshSession {
 public:
  GmshSession() {
    gmsh::initialize(0, nullptr, /*readConfigFiles=*/false);
    gmsh::option::setNumber("General.Terminal", 0);
  }
  ~GmshSession() {
    try {
      gmsh::finalize();
    } catch (...) {
    }
  }
  GmshSession(const GmshSession&) = delete;
  GmshSession& operator=(const GmshSession&) = delete;
};

// The line elements of one 1D physical group.
struct GmshLineGroup {
  int tag = 0;                       // physical tag
  std::string name;                  // as in the file; empty when unnamed
  std::vector<std::size_t> elements;  // element tags, one per line
  std::vector<std::size_t> nodes;     // node tags of the two corners, per line
};

// What ReadGmshMesh needs from the file, in Gmsh's own numbering and in
// file units.
struct GmshContent {
  std::vector<std::size_t> node_tags;
  std::vector<double> node_xyz;        // x, y, z per entry of node_tags
  std::vector<std::size_t> triangles;  // three corner node tags per triangle
  std::vector<std::string> unsupported_2d;  // Gmsh names of other 2D element types
  std::vector<GmshLineGroup> line_groups;
  std::vector<std::string> unsupported_1d;  // "type name in group name"
};

std::string ElementTypeName(int type) {
  std::string name;
  int dim = 0, order = 0, num_nodes = 0, num_primary = 0;
  std::vector<double> local;
  gmsh::model::mesh::getElementProperties(type, name, dim, order, num_nodes, local, num_primary);
  return fmt::format("{} (type {})", name, type);
}

// Appends the first `corners` node tags of each element of `type` on the
// entity (dim, entity) (entity < 0: all entities of that dimension).
void AppendCorners(int type, int entity, std::size_t corners,
                   std::vector<std::size_t>* element_tags,
                   std::vector<std::size_t>* corner_tags) {
  std::vector<std::size_t> elements, nodes;
  gmsh::model::mesh::getElementsByType(type, elements, nodes, entity);
  if (elements.empty()) return;
  const std::size_t per_element = nodes.size() / elements.size();
  for (std::size_t e = 0; e < elements.size(); ++e) {
    if (element_tags) element_tags->push_back(elements[e]);
    for (std::size_t k = 0; k < corners; ++k)
      corner_tags->push_back(nodes[e * per_element + k]);
  }
}

// Reads the file with Gmsh; Gmsh reports errors by throwing std::string.
GmshContent LoadWithGmsh(const std::string& path) {
  std::lock_guard<std::mutex> lock(GmshMutex());
  GmshContent c;
  try {
    GmshSession session;
    gmsh::open(path);

    std::vector<double> parametric;
    gmsh::model::mesh::getNodes(c.node_tags, c.node_xyz, parametric, -1, -1,
                                /*includeBoundary=*/false, /*returnParametricCoord=*/false);

    std::vector<int> types;
    gmsh::model::mesh::getElementTypes(types, 2);
    for (int type : types) {
      if (type == kGmshTriangle3 || type == kGmshTriangle6)
        AppendCorners(type, -1, 3, nullptr, &c.triangles);
      else
        c.unsupported_2d.push_back(ElementTypeName(type));
    }

    gmsh::vectorpair groups;
    gmsh::model::getPhysicalGroups(groups, 1);
    for (const auto& [dim, tag] : groups) {
      GmshLineGroup g;
      g.tag = tag;
      gmsh::model::getPhysicalName(dim, tag, g.name);
      std::vector<int> entities;
      gmsh::model::getEntitiesForPhysicalGroup(dim, tag, entities);
      for (int entity : entities) {
        std::vector<int> line_types;
        gmsh::model::mesh::getElementTypes(line_types, 1, entity);
        for (int type : line_types) {
          if (type == kGmshLine2 || type == kGmshLine3)
            AppendCorners(type, entity, 2, &g.elements, &g.nodes);
          else
            c.unsupported_1d.push_back(
                fmt::format("{} in group \"{}\"", ElementTypeName(type), g.name));
        }
      }
      c.line_groups.push_back(std::move(g));
    }
  } catch (const std::string& gmsh_error) {
    throw std::runtime_error(
        fmt::format("gmsh mesh '{}': Gmsh could not read the file: {}", path, gmsh_error));
  }
  return c;
}

std::uint64_t EdgeKey(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
}

}  // namespace

bool GmshImportOptions::IsValid(std::string* error) const {
  auto fail = [&](std::string msg) {
    *error = std::move(msg);
    return false;
  };
  if (path.empty()) return fail("path must name a .msh file (it is empty)");
  if (!(std::isfinite(scale_to_m) && scale_to_m > 0))
    return fail(fmt::format("scale_to_m = {} must be a finite number > 0", scale_to_m));
  std::vector<std::string> walls;
  for (const auto& n : wall_groups) {
    if (n.empty()) return fail("wall_groups contains an empty name");
    walls.push_back(Lower(n));
  }
  for (const auto& n : open_groups) {
    if (n.empty()) return fail("open_groups contains an empty name");
    if (Contains(walls, Lower(n)))
      return fail(fmt::format(
          "physical group name \"{}\" is in both wall_groups and open_groups "
          "(names are compared case-insensitively)", n));
  }
  return true;
}

Mesh ReadGmshMesh(const GmshImportOptions& options) {
  const std::string& path = options.path;
  const std::string where = fmt::format("gmsh mesh '{}'", path);
  std::string error;
  if (!options.IsValid(&error))
    throw std::invalid_argument(fmt::format("{}: invalid import options: {}", where, error));

  // Gmsh itself ignores a missing file silently.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(fmt::format(
        "{}: cannot open the file: {}", where,
        std::filesystem::exists(path, ec) ? "not a regular file" : "no such file"));
  if (!std::ifstream(path, std::ios::binary).good())
    throw std::runtime_error(fmt::format("{}: cannot open the file for reading", where));

  const GmshContent c = LoadWithGmsh(path);

  if (!c.unsupported_2d.empty())
    throw std::invalid_argument(fmt::format(
        "{}: unsupported 2D elements {}; only 3-node and 6-node triangles are accepted",
        where, Join(c.unsupported_2d)));
  if (c.triangles.empty())
    throw std::invalid_argument(fmt::format(
        "{}: no triangles (when the file was written with physical groups defined, only "
        "elements in physical groups are saved: put the surface in a physical group, or "
        "save with Mesh.SaveAll = 1)",
        where));
  if (!c.unsupported_1d.empty())
    throw std::invalid_argument(fmt::format(
        "{}: unsupported 1D elements {}; only 2-node and 3-node lines are accepted", where,
        Join(c.unsupported_1d)));

  // Position of each Gmsh node tag in c.node_tags.
  std::unordered_map<std::size_t, std::size_t> position_of;
  position_of.reserve(c.node_tags.size());
  for (std::size_t k = 0; k < c.node_tags.size(); ++k) position_of.emplace(c.node_tags[k], k);

  // Compact numbering: the node tags used by triangles, in increasing order.
  std::vector<std::size_t> used(c.triangles);
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  std::unordered_map<std::size_t, int> index_of;
  index_of.reserve(used.size());
  for (std::size_t k = 0; k < used.size(); ++k) index_of.emplace(used[k], static_cast<int>(k));

  // File-unit coordinates of the used nodes.
  std::vector<Eigen::Vector3d> xyz(used.size());
  for (std::size_t k = 0; k < used.size(); ++k) {
    auto it = position_of.find(used[k]);
    if (it == position_of.end())
      throw std::invalid_argument(
          fmt::format("{}: a triangle references node tag {}, which has no coordinates",
                      where, used[k]));
    const double* p = &c.node_xyz[3 * it->second];
    xyz[k] = Eigen::Vector3d(p[0], p[1], p[2]);
  }

  Eigen::Vector3d lo = xyz[0], hi = xyz[0];
  for (const auto& p : xyz) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // Planar extent of omega, file units.
  const double extent = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  if (hi.z() - lo.z() > 1e-9 * extent)
    throw std::invalid_argument(fmt::format(
        "{}: the triangulation is not in a plane z = const: z ranges over [{:.9g}, {:.9g}] "
        "(file units) across an x-y extent of {:.9g}",
        where, lo.z(), hi.z(), extent));

  std::vector<Eigen::Vector2d> nodes_m(used.size());
  for (std::size_t k = 0; k < used.size(); ++k)
    nodes_m[k] = options.scale_to_m * Eigen::Vector2d(xyz[k].x(), xyz[k].y());

  std::vector<std::array<int, 3>> cells(c.triangles.size() / 3);
  for (std::size_t i = 0; i < cells.size(); ++i)
    for (int a = 0; a < 3; ++a) cells[i][a] = index_of.at(c.triangles[3 * i + a]);

  // Number of triangles on each edge of the triangulation: 1 on the boundary.
  std::unordered_map<std::uint64_t, int> triangles_on_edge;
  triangles_on_edge.reserve(2 * cells.size());
  for (const auto& t : cells)
    for (int a = 0; a < 3; ++a) ++triangles_on_edge[EdgeKey(t[a], t[(a + 1) % 3])];

  std::vector<std::string> wall_names, open_names;
  for (const auto& n : options.wall_groups) wall_names.push_back(Lower(n));
  for (const auto& n : options.open_groups) open_names.push_back(Lower(n));
  const std::string allowed = fmt::format(
      "allowed names (case-insensitive): wall: {}; open: {}", QuotedList(options.wall_groups),
      QuotedList(options.open_groups));

  // The kind of each listed boundary edge, and the group that gave it.
  struct Marked {
    BoundaryKind kind;
    const GmshLineGroup* group;
  };
  std::map<std::uint64_t, Marked> marked;
  std::vector<Mesh::Boundary> boundary;
  for (const auto& g : c.line_groups) {
    if (g.name.empty())
      throw std::invalid_argument(fmt::format(
          "{}: 1D physical group with tag {} has no name, so its boundary kind is unknown; {}",
          where, g.tag, allowed));
    const std::string lowered = Lower(g.name);
    BoundaryKind kind;
    if (Contains(wall_names, lowered)) kind = BoundaryKind::kWall;
    else if (Contains(open_names, lowered)) kind = BoundaryKind::kOpen;
    else
      throw std::invalid_argument(fmt::format(
          "{}: 1D physical group \"{}\" (tag {}) is not a known boundary name; {}", where,
          g.name, g.tag, allowed));

    for (std::size_t e = 0; e < g.elements.size(); ++e) {
      const std::size_t ta = g.nodes[2 * e], tb = g.nodes[2 * e + 1];
      auto describe = [&](std::size_t tag) {
        auto it = position_of.find(tag);
        if (it == position_of.end()) return fmt::format("node {}", tag);
        const double* p = &c.node_xyz[3 * it->second];
        return fmt::format("node {} at ({:.9g}, {:.9g}) m", tag, options.scale_to_m * p[0],
                           options.scale_to_m * p[1]);
      };
      auto not_boundary = [&](const char* why) {
        return std::invalid_argument(fmt::format(
            "{}: line element {} of 1D physical group \"{}\" (from {} to {}) is not an edge "
            "on the boundary of the triangulation: {}",
            where, g.elements[e], g.name, describe(ta), describe(tb), why));
      };
      auto ia = index_of.find(ta), ib = index_of.find(tb);
      if (ia == index_of.end() || ib == index_of.end())
        throw not_boundary("a node is not a vertex of any triangle");
      const std::uint64_t key = EdgeKey(ia->second, ib->second);
      auto count = triangles_on_edge.find(key);
      if (count == triangles_on_edge.end()) throw not_boundary("no triangle has this edge");
      if (count->second != 1) throw not_boundary("the edge is interior (shared by triangles)");

      auto [it, inserted] = marked.emplace(key, Marked{kind, &g});
      if (!inserted) {
        if (it->second.kind != kind)
          throw std::invalid_argument(fmt::format(
              "{}: the boundary edge from {} to {} is in 1D physical groups \"{}\" ({}) and "
              "\"{}\" ({})",
              where, describe(ta), describe(tb), it->second.group->name,
              BoundaryKindName(it->second.kind), g.name, BoundaryKindName(kind)));
        continue;
      }
      boundary.push_back({{ia->second, ib->second}, kind});
    }
  }

  for (const auto& t : cells)
    for (int a = 0; a < 3; ++a) {
      const int p = t[a], q = t[(a + 1) % 3];
      const std::uint64_t key = EdgeKey(p, q);
      if (triangles_on_edge.at(key) == 1 && !marked.count(key))
        boundary.push_back({{p, q}, options.default_kind});
    }

  try {
    return Mesh::Build(std::move(nodes_m), std::move(cells), boundary);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: {}", where, e.what()));
  }
}

}  // namespace rowflow
