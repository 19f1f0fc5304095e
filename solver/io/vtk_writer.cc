#include "solver/io/vtk_writer.h"

#include <fmt/format.h>

#include <cmath>
#include <iterator>
#include <set>
#include <stdexcept>

#include "solver/io/atomic_file.h"

namespace rowflow::io {

namespace {

// VTK cell type of a linear triangle.
constexpr int kVtkTriangle = 5;
// Values per line in ASCII data arrays; only affects readability.
constexpr int kValuesPerLine = 24;

// `text` escaped for use inside a double-quoted XML attribute.
std::string XmlAttribute(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

void CheckField(const std::string& kind, const std::string& name, std::size_t size,
                int num_cells, std::set<std::string>& seen) {
  if (name.empty())
    throw std::invalid_argument(fmt::format("FormatVtu: a {} field has an empty name", kind));
  if (!seen.insert(name).second)
    throw std::invalid_argument(
        fmt::format("FormatVtu: field name '{}' is used by more than one field", name));
  if (size != static_cast<std::size_t>(num_cells))
    throw std::invalid_argument(fmt::format(
        "FormatVtu: {} field '{}' has {} values but the mesh has {} cells", kind, name, size,
        num_cells));
}

// Appends `count` values produced by `value(k)` as space-separated text,
// kValuesPerLine to a line.
template <typename ValueAt>
void AppendValues(fmt::memory_buffer& out, std::size_t count, ValueAt value) {
  for (std::size_t k = 0; k < count; ++k) {
    const char* sep = k == 0 ? "" : (k % kValuesPerLine == 0 ? "\n" : " ");
    fmt::format_to(std::back_inserter(out), "{}{}", sep, value(k));
  }
  fmt::format_to(std::back_inserter(out), "\n");
}

}  // namespace

std::string FormatVtu(const Mesh& mesh, const std::vector<CellField>& scalars,
                      const std::vector<CellVectorField>& vectors, double z_offset_m) {
  const int nc = mesh.num_cells();
  const int nn = mesh.num_nodes();
  std::set<std::string> names;
  for (const auto& f : scalars) CheckField("scalar", f.name, f.values.size(), nc, names);
  for (const auto& f : vectors) CheckField("vector", f.name, f.values.size(), nc, names);

  fmt::memory_buffer out;
  auto put = [&out]<typename... T>(fmt::format_string<T...> format, T&&... args) {
    fmt::format_to(std::back_inserter(out), format, std::forward<T>(args)...);
  };

  put("<?xml version=\"1.0\"?>\n");
  put("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n");
  put("  <UnstructuredGrid>\n");
  put("    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", nn, nc);

  put("      <Points>\n");
  put("        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" "
      "format=\"ascii\">\n");
  for (int n = 0; n < nn; ++n)
    put("{} {} {}\n", mesh.node(n).x(), mesh.node(n).y(), z_offset_m);
  put("        </DataArray>\n");
  put("      </Points>\n");

  put("      <Cells>\n");
  put("        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
  AppendValues(out, 3 * static_cast<std::size_t>(nc),
               [&](std::size_t k) { return mesh.cell_nodes(static_cast<int>(k / 3))[k % 3]; });
  put("        </DataArray>\n");
  put("        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
  AppendValues(out, nc, [](std::size_t k) { return 3 * (k + 1); });
  put("        </DataArray>\n");
  put("        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
  AppendValues(out, nc, [](std::size_t) { return kVtkTriangle; });
  put("        </DataArray>\n");
  put("      </Cells>\n");

  put("      <CellData");
  if (!scalars.empty()) put(" Scalars=\"{}\"", XmlAttribute(scalars.front().name));
  if (!vectors.empty()) put(" Vectors=\"{}\"", XmlAttribute(vectors.front().name));
  put(">\n");
  for (const auto& f : scalars) {
    put("        <DataArray type=\"Float64\" Name=\"{}\" format=\"ascii\">\n",
        XmlAttribute(f.name));
    AppendValues(out, f.values.size(), [&](std::size_t k) { return f.values[k]; });
    put("        </DataArray>\n");
  }
  for (const auto& f : vectors) {
    put("        <DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"3\" "
        "format=\"ascii\">\n",
        XmlAttribute(f.name));
    for (const auto& v : f.values) put("{} {} 0\n", v.x(), v.y());
    put("        </DataArray>\n");
  }
  put("      </CellData>\n");

  put("    </Piece>\n");
  put("  </UnstructuredGrid>\n");
  put("</VTKFile>\n");
  return fmt::to_string(out);
}

PvdCollection::PvdCollection(std::filesystem::path pvd_path)
    : pvd_path_(std::move(pvd_path)) {}

void PvdCollection::Add(double time_s, const std::string& vtu_file_name_relative) {
  if (!std::isfinite(time_s))
    throw std::invalid_argument(fmt::format("PvdCollection::Add: time {} s of '{}' is not finite",
                                            time_s, vtu_file_name_relative));
  frames_.emplace_back(time_s, vtu_file_name_relative);
}

std::string PvdCollection::Format() const {
  fmt::memory_buffer out;
  auto it = std::back_inserter(out);
  fmt::format_to(it, "<?xml version=\"1.0\"?>\n");
  fmt::format_to(it,
                 "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
  fmt::format_to(it, "  <Collection>\n");
  for (const auto& [time_s, file] : frames_)
    fmt::format_to(it, "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>\n",
                   time_s, XmlAttribute(file));
  fmt::format_to(it, "  </Collection>\n");
  fmt::format_to(it, "</VTKFile>\n");
  return fmt::to_string(out);
}

void PvdCollection::Write() const { WriteFileAtomically(pvd_path_, Format()); }

}  // namespace rowflow::io
