#include "solver/io/vtk_writer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace rowflow::io {
namespace {

namespace fs = std::filesystem;

// The unit square split along its diagonal (0,0)-(1,1).
Mesh TwoTriangles() {
  return Mesh::Build({{0, 0}, {1, 0}, {1, 1}, {0, 1}}, {{0, 1, 2}, {0, 2, 3}}, {});
}

int Count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (auto pos = text.find(needle); pos != std::string::npos;
       pos = text.find(needle, pos + needle.size()))
    ++n;
  return n;
}

// The text between the opening tag of the DataArray named `name` and its
// closing tag, without the indentation of the closing tag.
std::string ArrayText(const std::string& vtu, const std::string& name) {
  const auto tag = vtu.find("Name=\"" + name + "\"");
  if (tag == std::string::npos) return {};
  const auto begin = vtu.find('>', tag) + 1;
  std::string text = vtu.substr(begin, vtu.find("</DataArray>", begin) - begin);
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

TEST(VtuTest, HasTheMeshAndTheFields) {
  const Mesh mesh = TwoTriangles();
  const std::string vtu =
      FormatVtu(mesh, {{"eta_m", {0.1, -0.2}}, {"depth_m", {1.0, 1.5}}},
                {{"velocity_m_per_s", {Eigen::Vector2d(3, 4), Eigen::Vector2d(-1, 0.5)}}});

  EXPECT_EQ(vtu.rfind("<?xml", 0), 0u);
  EXPECT_NE(vtu.find("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
                     "byte_order=\"LittleEndian\""),
            std::string::npos);
  EXPECT_NE(vtu.find("NumberOfPoints=\"4\" NumberOfCells=\"2\""), std::string::npos);
  EXPECT_NE(vtu.find("0 1 2 0 2 3"), std::string::npos);
  EXPECT_EQ(ArrayText(vtu, "connectivity"), "\n0 1 2 0 2 3\n");
  EXPECT_EQ(ArrayText(vtu, "offsets"), "\n3 6\n");
  EXPECT_EQ(ArrayText(vtu, "types"), "\n5 5\n");
  EXPECT_EQ(ArrayText(vtu, "Points"), "\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n");
  EXPECT_EQ(ArrayText(vtu, "eta_m"), "\n0.1 -0.2\n");
  EXPECT_EQ(ArrayText(vtu, "depth_m"), "\n1 1.5\n");
  EXPECT_EQ(ArrayText(vtu, "velocity_m_per_s"), "\n3 4 0\n-1 0.5 0\n");
  EXPECT_NE(vtu.find("Name=\"velocity_m_per_s\" NumberOfComponents=\"3\""),
            std::string::npos);
  EXPECT_NE(vtu.find("<CellData Scalars=\"eta_m\" Vectors=\"velocity_m_per_s\">"),
            std::string::npos);
  // Every opened element is closed.
  EXPECT_EQ(Count(vtu, "<DataArray"), Count(vtu, "</DataArray>"));
  EXPECT_EQ(Count(vtu, "<DataArray"), 7);  // points, 3 cell arrays, 3 fields
  EXPECT_EQ(vtu.substr(vtu.size() - 11), "</VTKFile>\n");
}

TEST(VtuTest, PointsAreAtTheZOffset) {
  const std::string vtu = FormatVtu(TwoTriangles(), {}, {}, -0.25);
  EXPECT_EQ(ArrayText(vtu, "Points"), "\n0 0 -0.25\n1 0 -0.25\n1 1 -0.25\n0 1 -0.25\n");
  EXPECT_NE(vtu.find("<CellData>"), std::string::npos);
}

TEST(VtuTest, ValuesRoundTrip) {
  const double a = 0.1 + 0.2, b = 1.0 / 3.0;
  const std::string vtu = FormatVtu(TwoTriangles(), {{"x", {a, b}}}, {});
  std::istringstream in(ArrayText(vtu, "x"));
  std::string sa, sb;
  in >> sa >> sb;
  EXPECT_EQ(std::strtod(sa.c_str(), nullptr), a) << sa;
  EXPECT_EQ(std::strtod(sb.c_str(), nullptr), b) << sb;
}

TEST(VtuTest, EscapesFieldNames) {
  const std::string vtu = FormatVtu(TwoTriangles(), {{"a<b & \"c\"", {0, 0}}}, {});
  EXPECT_NE(vtu.find("Name=\"a&lt;b &amp; &quot;c&quot;\""), std::string::npos);
}

TEST(VtuTest, ThrowsOnWrongScalarFieldSize) {
  try {
    FormatVtu(TwoTriangles(), {{"eta_m", {0.0, 1.0, 2.0}}}, {});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("eta_m"), std::string::npos) << what;
    EXPECT_NE(what.find("3 values"), std::string::npos) << what;
    EXPECT_NE(what.find("2 cells"), std::string::npos) << what;
  }
}

TEST(VtuTest, ThrowsOnWrongVectorFieldSize) {
  try {
    FormatVtu(TwoTriangles(), {}, {{"velocity_m_per_s", {Eigen::Vector2d(0, 0)}}});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("velocity_m_per_s"), std::string::npos) << what;
    EXPECT_NE(what.find("1 values"), std::string::npos) << what;
    EXPECT_NE(what.find("2 cells"), std::string::npos) << what;
  }
}

TEST(VtuTest, ThrowsOnDuplicateOrEmptyNames) {
  EXPECT_THROW(FormatVtu(TwoTriangles(), {{"u", {0, 0}}}, {{"u", {{0, 0}, {0, 0}}}}),
               std::invalid_argument);
  EXPECT_THROW(FormatVtu(TwoTriangles(), {{"", {0, 0}}}, {}), std::invalid_argument);
}

TEST(VtuTest, WrapsLongArrays) {
  // 15 separate triangles along a strip: 45 connectivity values, 24 on the
  // first line and 21 on the second.
  std::vector<Eigen::Vector2d> nodes;
  std::vector<std::array<int, 3>> cells;
  for (int k = 0; k <= 15; ++k) {
    nodes.emplace_back(k, 0);
    nodes.emplace_back(k, 1);
  }
  for (int k = 0; k < 15; ++k) cells.push_back({2 * k, 2 * k + 2, 2 * k + 1});
  const Mesh mesh = Mesh::Build(nodes, cells, {});
  const std::string vtu = FormatVtu(mesh, {{"h_m", std::vector<double>(15, 0.5)}}, {});
  EXPECT_EQ(Count(ArrayText(vtu, "h_m"), "0.5"), 15);
  const std::string conn = ArrayText(vtu, "connectivity");
  EXPECT_EQ(Count(conn, "\n"), 3);
  EXPECT_EQ(conn.substr(conn.size() - 9), "28 30 29\n");
}

class PvdTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("rowflow_vtk_writer_test_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static std::string Read(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }

  fs::path dir_;
};

TEST_F(PvdTest, ListsTheFramesWithTheirTimesteps) {
  const fs::path pvd = dir_ / "surface.pvd";
  PvdCollection collection(pvd);
  collection.Add(0.0, "surface_000000.vtu");
  collection.Add(0.5, "surface_000001.vtu");
  collection.Write();

  const std::string text = Read(pvd);
  EXPECT_EQ(text, collection.Format());
  EXPECT_NE(text.find("<VTKFile type=\"Collection\" version=\"0.1\""), std::string::npos);
  EXPECT_EQ(Count(text, "<DataSet "), 2);
  EXPECT_NE(text.find("<DataSet timestep=\"0\" group=\"\" part=\"0\" "
                      "file=\"surface_000000.vtu\"/>"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("<DataSet timestep=\"0.5\" group=\"\" part=\"0\" "
                      "file=\"surface_000001.vtu\"/>"),
            std::string::npos)
      << text;
  EXPECT_LT(text.find("surface_000000.vtu"), text.find("surface_000001.vtu"));
  EXPECT_NE(text.find("<Collection>"), std::string::npos);
  EXPECT_NE(text.find("</Collection>"), std::string::npos);
  EXPECT_EQ(text.substr(text.size() - 11), "</VTKFile>\n");
}

TEST_F(PvdTest, RewritingAfterEachFrameKeepsEveryFrame) {
  const fs::path pvd = dir_ / "surface.pvd";
  PvdCollection collection(pvd);
  for (int k = 0; k < 5; ++k) {
    collection.Add(0.1 * k, "f" + std::to_string(k) + ".vtu");
    collection.Write();
    EXPECT_EQ(Count(Read(pvd), "<DataSet "), k + 1);
  }
  EXPECT_EQ(collection.num_frames(), 5);
  EXPECT_NE(Read(pvd).find("timestep=\"0.30000000000000004\""), std::string::npos);
  int files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1);
}

TEST_F(PvdTest, EmptyCollectionIsValid) {
  const std::string text = PvdCollection(dir_ / "empty.pvd").Format();
  EXPECT_EQ(Count(text, "<DataSet "), 0);
  EXPECT_NE(text.find("<Collection>\n  </Collection>"), std::string::npos);
}

TEST_F(PvdTest, RejectsNonFiniteTime) {
  PvdCollection collection(dir_ / "surface.pvd");
  EXPECT_THROW(collection.Add(std::nan(""), "a.vtu"), std::invalid_argument);
  EXPECT_EQ(collection.num_frames(), 0);
}

TEST_F(PvdTest, WriteThrowsForAMissingDirectory) {
  PvdCollection collection(dir_ / "missing" / "surface.pvd");
  collection.Add(0.0, "a.vtu");
  EXPECT_THROW(collection.Write(), std::runtime_error);
}

}  // namespace
}  // namespace rowflow::io
