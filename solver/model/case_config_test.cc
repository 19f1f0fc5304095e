#include "solver/model/case_config.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "solver/io/config_reader.h"

namespace rowflow {
namespace {

namespace fs = std::filesystem;

constexpr const char* kTime = "[time]\ndt_s = 0.05\nend_time_s = 1.0\n";

// The message of the io::ConfigError thrown by f (a test failure if none is).
std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const io::ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected io::ConfigError, got: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "expected io::ConfigError";
  return "";
}

std::string ParseError(const std::string& toml) {
  return ErrorOf([&] { ParseCaseConfig(toml, "test.toml"); });
}

::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream f(path);
  f << text;
}

// Offset table of a small hull, valid.
constexpr const char* kOffsets =
    "x_m,half_breadth_m,depth_m\n"
    "-2.0,0.05,0.05\n"
    "0.0,0.30,0.20\n"
    "2.0,0.05,0.05\n";

// A fresh folder per test under ::testing::TempDir(), removed afterwards.
class CaseConfigFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("rowflow_case_config_test_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A case with an offset-table hull read from `csv_path` (as written in TOML).
  static std::string OffsetCase(const std::string& csv_path) {
    return std::string("[hull]\nshape = \"offset_table\"\noffsets_csv = \"") + csv_path +
           "\"\nsubgrid_refinement = 2\n" + kTime;
  }

  fs::path dir_;
};

TEST(CaseConfig, MinimalCaseHasTheDocumentedDefaults) {
  const CaseConfig c = ParseCaseConfig(kTime, "test.toml");
  const CaseConfig d;  // defaults documented in the option headers
  EXPECT_EQ(c.source_path, "test.toml");
  EXPECT_EQ(c.name, "case");
  EXPECT_EQ(c.frame, "inertial");
  EXPECT_EQ(c.time.dt_s, 0.05);
  EXPECT_EQ(c.time.end_time_s, 1.0);
  EXPECT_EQ(c.initial_level_m, 0.0);

  // Mesh: the paper's 15 m square basin, 0.25 m spacing, walls all round.
  EXPECT_EQ(c.mesh.source, "rectangle");
  const RectangleMeshOptions& r = c.mesh.rectangle;
  EXPECT_EQ(r.x_min_m, -7.5);
  EXPECT_EQ(r.x_max_m, 7.5);
  EXPECT_EQ(r.y_min_m, -7.5);
  EXPECT_EQ(r.y_max_m, 7.5);
  EXPECT_EQ(r.spacing_m, 0.25);
  EXPECT_EQ(r.refine_spacing_m, 0.0);
  EXPECT_EQ(r.refine_x_min_m, d.mesh.rectangle.refine_x_min_m);
  EXPECT_EQ(r.refine_x_max_m, d.mesh.rectangle.refine_x_max_m);
  EXPECT_EQ(r.refine_y_min_m, d.mesh.rectangle.refine_y_min_m);
  EXPECT_EQ(r.refine_y_max_m, d.mesh.rectangle.refine_y_max_m);
  EXPECT_EQ(r.grading_length_m, d.mesh.rectangle.grading_length_m);
  EXPECT_EQ(r.west, BoundaryKind::kWall);
  EXPECT_EQ(r.east, BoundaryKind::kWall);
  EXPECT_EQ(r.south, BoundaryKind::kWall);
  EXPECT_EQ(r.north, BoundaryKind::kWall);

  // Flow.
  const FlowOptions& f = c.flow;
  EXPECT_EQ(f.gravity_m_s2, 9.81);
  EXPECT_EQ(f.density_kg_m3, 1000.0);
  EXPECT_EQ(f.depth_m, 3.0);
  EXPECT_EQ(f.num_layers, 1);
  EXPECT_EQ(f.theta, 0.55);
  EXPECT_EQ(f.horizontal_viscosity_m2_s, 0.0);
  EXPECT_EQ(f.vertical_viscosity_m2_s, 1e-4);
  EXPECT_EQ(f.chezy_m05_s, 0.0);
  EXPECT_EQ(f.backtrack_courant, 0.5);
  EXPECT_EQ(f.surface_iterations, 1);
  EXPECT_EQ(f.sponge_width_m, 0.0);
  EXPECT_EQ(f.sponge_rate_per_s, 2.0);

  // Contact.
  EXPECT_EQ(c.contact.type, "active_set");
  EXPECT_EQ(c.contact.max_newton_iterations, 50);
  EXPECT_EQ(c.contact.uzawa_rho_m_s2, 9.81);
  EXPECT_EQ(c.contact.uzawa_epsilon, 1e-9);
  EXPECT_EQ(c.contact.max_uzawa_iterations, 5000);

  // Hull: the paper's semi-ellipsoid (section 4.1), 4 x 4 Psi samples per cell.
  EXPECT_TRUE(c.hull.enabled);
  EXPECT_EQ(c.hull.shape, "semi_ellipsoid");
  EXPECT_EQ(c.hull.length_m, 6.0);
  EXPECT_EQ(c.hull.breadth_m, 0.8);
  EXPECT_EQ(c.hull.height_m, 0.6);
  EXPECT_EQ(c.hull.offsets_csv, "");
  EXPECT_EQ(c.hull.subgrid_refinement, 4);

  // Motion: at rest at the origin.
  EXPECT_EQ(c.motion.x0_m, 0.0);
  EXPECT_EQ(c.motion.y_m, 0.0);
  EXPECT_EQ(c.motion.z_m, 0.0);
  EXPECT_EQ(c.motion.speed_m_s, 0.0);
  EXPECT_EQ(c.motion.ramp_time_s, 0.0);
  EXPECT_EQ(c.motion.heave_amplitude_m, 0.0);
  EXPECT_EQ(c.motion.heave_period_s, 1.0);
  EXPECT_EQ(c.motion.pitch_deg, 0.0);
  EXPECT_EQ(c.motion.pitch_amplitude_deg, 0.0);
  EXPECT_EQ(c.motion.pitch_period_s, 1.0);

  // Output: final frame only, probes every step, no wake measurement.
  EXPECT_EQ(c.output.fields_interval_s, 0.0);
  EXPECT_EQ(c.output.probes_interval_s, 0.0);
  EXPECT_TRUE(c.output.probes_m.empty());
  EXPECT_FALSE(c.output.wake_angle);
  EXPECT_EQ(c.output.wake_y_min_m, 2.0);
  EXPECT_EQ(c.output.wake_y_max_m, 6.0);
  EXPECT_EQ(c.output.wake_lines, 9);
  EXPECT_EQ(c.output.wake_threshold, 0.3);

  EXPECT_EQ(MakeHullShape(c.hull)->name(), d.hull.shape);
}

TEST(CaseConfig, ValuesGivenAreRead) {
  const CaseConfig c = ParseCaseConfig(R"(
name = "read_back"
frame = "boat_fixed"
[mesh]
x_min_m = -4.0
x_max_m = 4.0
y_min_m = -2.0
y_max_m = 3.0
spacing_m = 0.5
west = "open"
north = "open"
[flow]
depth_m = 2.0
theta = 0.75
num_layers = 3
surface_iterations = 2
[contact]
solver = "uzawa"
[hull]
subgrid_refinement = 1
length_m = 2.0
[motion]
speed_m_s = 3.5
[initial]
level_m = 0.1
[output]
probes_m = [[0.0, 1.0], [1.5, -1.0]]
[output.wake_angle]
enabled = true
lines = 5
[time]
dt_s = 0.01
end_time_s = 2.0
)",
                                       "test.toml");
  EXPECT_EQ(c.name, "read_back");
  EXPECT_EQ(c.frame, "boat_fixed");
  EXPECT_EQ(c.mesh.rectangle.x_min_m, -4.0);
  EXPECT_EQ(c.mesh.rectangle.y_max_m, 3.0);
  EXPECT_EQ(c.mesh.rectangle.spacing_m, 0.5);
  EXPECT_EQ(c.mesh.rectangle.west, BoundaryKind::kOpen);
  EXPECT_EQ(c.mesh.rectangle.east, BoundaryKind::kWall);
  EXPECT_EQ(c.mesh.rectangle.north, BoundaryKind::kOpen);
  EXPECT_EQ(c.flow.depth_m, 2.0);
  EXPECT_EQ(c.flow.theta, 0.75);
  EXPECT_EQ(c.flow.num_layers, 3);
  EXPECT_EQ(c.flow.surface_iterations, 2);
  EXPECT_EQ(c.contact.type, "uzawa");
  EXPECT_EQ(c.hull.subgrid_refinement, 1);
  EXPECT_EQ(c.hull.length_m, 2.0);
  EXPECT_EQ(c.motion.speed_m_s, 3.5);
  EXPECT_EQ(c.initial_level_m, 0.1);
  ASSERT_EQ(c.output.probes_m.size(), 2u);
  EXPECT_EQ(c.output.probes_m[1][0], 1.5);
  EXPECT_EQ(c.output.probes_m[1][1], -1.0);
  EXPECT_TRUE(c.output.wake_angle);
  EXPECT_EQ(c.output.wake_lines, 5);
  EXPECT_EQ(c.time.dt_s, 0.01);
  EXPECT_EQ(c.time.end_time_s, 2.0);
}

TEST(CaseConfig, TheTimeStepAndEndTimeAreRequired) {
  EXPECT_EQ(ParseError(""), "test.toml: time.dt_s is required (a number in [1e-06, 100])");
  EXPECT_EQ(ParseError("[time]\ndt_s = 0.1\n"),
            "test.toml: time.end_time_s is required (a number in [0, 10000000])");
  EXPECT_EQ(ParseError("[time]\nend_time_s = 1.0\n"),
            "test.toml: time.dt_s is required (a number in [1e-06, 100])");
}

TEST(CaseConfig, UnknownTopLevelKeyIsRejectedNamingIt) {
  const std::string e = ParseError(std::string("nmae = \"typo\"\n") + kTime);
  EXPECT_TRUE(Contains(e, "test.toml: unknown key 'nmae' (known keys: ")) << e;
  EXPECT_TRUE(Contains(e, "\"name\"")) << e;
  EXPECT_TRUE(Contains(e, "\"time\"")) << e;
  // An unknown table too.
  const std::string t = ParseError(std::string("[flwo]\ntheta = 0.6\n") + kTime);
  EXPECT_TRUE(Contains(t, "unknown key 'flwo'")) << t;
  EXPECT_TRUE(Contains(t, "\"flow\"")) << t;
}

TEST(CaseConfig, UnknownNestedKeyIsRejectedNamingItsDottedPath) {
  const std::string e = ParseError(std::string("[flow]\nthetta = 0.6\n") + kTime);
  EXPECT_TRUE(Contains(e, "test.toml: unknown key 'flow.thetta' (known keys in [flow]: ")) << e;
  EXPECT_TRUE(Contains(e, "\"theta\"")) << e;
  EXPECT_TRUE(Contains(e, "\"depth_m\"")) << e;
  const std::string w =
      ParseError(std::string("[output.wake_angle]\nenabld = true\n") + kTime);
  EXPECT_TRUE(Contains(w, "unknown key 'output.wake_angle.enabld' (known keys in "
                          "[output.wake_angle]: "))
      << w;
  EXPECT_TRUE(Contains(w, "\"enabled\"")) << w;
  const std::string t = ParseError(std::string("[time]\ndt_s = 0.1\nend_time_s = 1\nstep = 1\n"));
  EXPECT_TRUE(Contains(t, "unknown key 'time.step' (known keys in [time]: \"dt_s\", "
                          "\"end_time_s\")"))
      << t;
}

TEST(CaseConfig, MeshSpacingMustBePositive) {
  EXPECT_EQ(ParseError(std::string("[mesh]\nspacing_m = 0\n") + kTime),
            "test.toml: mesh.spacing_m = 0 is out of range [0.0001, 10000]");
  EXPECT_EQ(ParseError(std::string("[mesh]\nspacing_m = -0.5\n") + kTime),
            "test.toml: mesh.spacing_m = -0.5 is out of range [0.0001, 10000]");
  // In range for the key but too coarse for the 15 m basin.
  EXPECT_EQ(ParseError(std::string("[mesh]\nspacing_m = 8.0\n") + kTime),
            "test.toml: mesh.spacing_m = 8 must be at most half the shorter side (15 m)");
  EXPECT_EQ(ParseError(std::string("[mesh]\nx_max_m = -8.0\n") + kTime),
            "test.toml: mesh.x_max_m = -8 must exceed mesh.x_min_m = -7.5");
}

TEST(CaseConfig, OutOfRangeValuesInEverySectionNameKeyValueAndRange) {
  struct Case {
    std::string toml, message;
  };
  const Case cases[] = {
      {"[flow]\ntheta = 0.4\n", "test.toml: flow.theta = 0.4 is out of range [0.5, 1]"},
      {"[flow]\ntheta = 1.2\n", "test.toml: flow.theta = 1.2 is out of range [0.5, 1]"},
      {"[flow]\nnum_layers = 0\n", "test.toml: flow.num_layers = 0 is out of range [1, 200]"},
      {"[flow]\nnum_layers = 2.5\n",
       "test.toml: flow.num_layers = 2.5 must be an integer in [1, 200]"},
      {"[flow]\nsurface_iterations = 0\n",
       "test.toml: flow.surface_iterations = 0 is out of range [1, 10]"},
      {"[contact]\nsolver = \"newton\"\n",
       "test.toml: contact.solver = \"newton\" is not one of \"active_set\", \"uzawa\""},
      {"[contact]\nmax_newton_iterations = 0\n",
       "test.toml: contact.max_newton_iterations = 0 is out of range [1, 1000]"},
      {"[contact]\nuzawa_rho_m_s2 = 20.0\n",
       "test.toml: contact.uzawa_rho_m_s2 = 20 is out of range [1e-06, 19.62]"},
      {"[hull]\nsubgrid_refinement = 17\n",
       "test.toml: hull.subgrid_refinement = 17 is out of range [1, 16]"},
      {"[hull]\nenabled = 1\n", "test.toml: hull.enabled = 1 must be true or false"},
      {"[hull]\nshape = \"box\"\n",
       "test.toml: hull.shape = \"box\" is not one of \"semi_ellipsoid\", \"offset_table\", \"racing_shell\", \"wigley\""},
      {"[motion]\nspeed_m_s = 31\n", "test.toml: motion.speed_m_s = 31 is out of range [0, 30]"},
      {"[motion]\npitch_deg = -12\n",
       "test.toml: motion.pitch_deg = -12 is out of range [-10, 10]"},
      {"[mesh]\nwest = \"closed\"\n",
       "test.toml: mesh.west = \"closed\" is not one of \"wall\", \"open\""},
      {"[mesh]\nsource = \"stl\"\n",
       "test.toml: mesh.source = \"stl\" is not one of \"rectangle\", \"gmsh\""},
      {"frame = \"body\"\n",
       "test.toml: frame = \"body\" is not one of \"inertial\", \"boat_fixed\""},
      {"[initial]\nlevel_m = 101\n", "test.toml: initial.level_m = 101 is out of range [-100, 100]"},
      {"[output]\nfields_interval_s = -1\n",
       "test.toml: output.fields_interval_s = -1 is out of range [0, 10000000]"},
      {"[output.wake_angle]\nthreshold = 1.0\n",
       "test.toml: output.wake_angle.threshold = 1 is out of range [0.01, 0.99]"},
      {"[output.wake_angle]\nlines = 1\n",
       "test.toml: output.wake_angle.lines = 1 is out of range [2, 1000]"},
      {"[output.wake_angle]\ny_min_m = 6.0\ny_max_m = 4.0\n",
       "test.toml: output.wake_angle.y_max_m = 4 must exceed output.wake_angle.y_min_m = 6"},
      {"[output]\nprobes_m = [[0, 1], [2]]\n",
       "test.toml: output.probes_m[1] = [ 2 ] must be a pair [x_m, y_m]"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.toml);
    EXPECT_EQ(ParseError(c.toml + kTime), c.message);
  }
  EXPECT_EQ(ParseError("[time]\ndt_s = 0\nend_time_s = 1\n"),
            "test.toml: time.dt_s = 0 is out of range [1e-06, 100]");
  EXPECT_EQ(ParseError("[time]\ndt_s = 0.1\nend_time_s = -1\n"),
            "test.toml: time.end_time_s = -1 is out of range [0, 10000000]");
  const std::string steps = ParseError("[time]\ndt_s = 1e-6\nend_time_s = 1000\n");
  EXPECT_TRUE(Contains(steps, "time.end_time_s / time.dt_s = ")) << steps;
  EXPECT_TRUE(Contains(steps, "exceeds 1e8")) << steps;
}

TEST(CaseConfig, UzawaNeedsOnePsiSamplePerCell) {
  const std::string e =
      ParseError(std::string("[contact]\nsolver = \"uzawa\"\n[hull]\nsubgrid_refinement = 2\n") +
                 kTime);
  EXPECT_TRUE(Contains(e, "test.toml: hull.subgrid_refinement = 2 must be 1 with "
                          "contact.solver = \"uzawa\""))
      << e;
  // The default refinement (4) is rejected the same way.
  const std::string d = ParseError(std::string("[contact]\nsolver = \"uzawa\"\n") + kTime);
  EXPECT_TRUE(Contains(d, "hull.subgrid_refinement = 4")) << d;
  EXPECT_TRUE(Contains(d, "contact.solver = \"uzawa\"")) << d;
  // Accepted with one sample per cell, or without a hull.
  EXPECT_NO_THROW(ParseCaseConfig(
      std::string("[contact]\nsolver = \"uzawa\"\n[hull]\nsubgrid_refinement = 1\n") + kTime,
      "test.toml"));
  EXPECT_NO_THROW(ParseCaseConfig(
      std::string("[contact]\nsolver = \"uzawa\"\n[hull]\nenabled = false\n") + kTime,
      "test.toml"));
}

TEST(CaseConfig, GmshMeshNeedsAFile) {
  EXPECT_EQ(ParseError(std::string("[mesh]\nsource = \"gmsh\"\n") + kTime),
            "test.toml: mesh.file is required");
  // Rectangle keys are accepted (and ignored) with a Gmsh mesh.
  const CaseConfig c = ParseCaseConfig(
      std::string("[mesh]\nsource = \"gmsh\"\nfile = \"/abs/basin.msh\"\nscale_to_m = 0.001\n") +
          kTime,
      "test.toml");
  EXPECT_EQ(c.mesh.source, "gmsh");
  EXPECT_EQ(c.mesh.gmsh.path, "/abs/basin.msh");
  EXPECT_EQ(c.mesh.gmsh.scale_to_m, 0.001);
  EXPECT_EQ(ParseError(std::string("[mesh]\nsource = \"gmsh\"\nfile = \"b.msh\"\n"
                                   "scale_to_m = 0\n") +
                       kTime),
            "test.toml: mesh.scale_to_m = 0 is out of range [1e-09, 1000000000]");
  // mesh.file only belongs to a Gmsh mesh.
  const std::string e = ParseError(std::string("[mesh]\nfile = \"b.msh\"\n") + kTime);
  EXPECT_TRUE(Contains(e, "unknown key 'mesh.file'")) << e;
}

TEST(CaseConfig, OffsetTableHullNeedsItsFile) {
  EXPECT_EQ(ParseError(std::string("[hull]\nshape = \"offset_table\"\n") + kTime),
            "test.toml: hull.offsets_csv is required");
}

TEST(CaseConfig, WigleyHullDefaultsToTheStandardFormOfItsLength) {
  const CaseConfig c =
      ParseCaseConfig(std::string("[hull]\nshape = \"wigley\"\nlength_m = 4.0\n") + kTime, "test.toml");
  EXPECT_DOUBLE_EQ(c.hull.length_m, 4.0);
  EXPECT_DOUBLE_EQ(c.hull.breadth_m, 0.4);
  EXPECT_DOUBLE_EQ(c.hull.draft_m, 0.25);
  EXPECT_DOUBLE_EQ(c.hull.freeboard_m, 0.125);
  const auto hull = MakeHullShape(c.hull);
  EXPECT_EQ(hull->name(), "wigley");
  EXPECT_DOUBLE_EQ(hull->max_depth_m(), 0.375);
  EXPECT_DOUBLE_EQ(hull->footprint_max_m().x(), 2.0);
  EXPECT_DOUBLE_EQ(hull->footprint_max_m().y(), 0.2);
  // The ellipsoid's height_m is not a Wigley key.
  EXPECT_TRUE(Contains(ParseError(std::string("[hull]\nshape = \"wigley\"\nheight_m = 0.2\n") + kTime),
                       "unknown key 'hull.height_m'"));
}

TEST(CaseConfig, ResistanceOutputNeedsAReferenceAreaAndAWindowInsideTheRun) {
  const std::string on = "[output.resistance]\nenabled = true\n";
  // Only the Wigley hull knows its design wetted area.
  const std::string e = ParseError(on + kTime);
  EXPECT_TRUE(Contains(e, "output.resistance.reference_area_m2 = 0")) << e;
  EXPECT_TRUE(Contains(e, "semi_ellipsoid")) << e;
  EXPECT_NO_THROW(
      ParseCaseConfig(on + "reference_area_m2 = 3.0\naverage_s = 0.5\n" + kTime, "test.toml"));
  EXPECT_NO_THROW(ParseCaseConfig("[hull]\nshape = \"wigley\"\n" + on + "average_s = 0.5\n" + kTime,
                                  "test.toml"));
  // The averaging window (2 s by default) must fit in the run (1 s here).
  const std::string w =
      ParseError("[hull]\nshape = \"wigley\"\n" + on + "average_s = 1.5\n" + kTime);
  EXPECT_TRUE(Contains(w, "output.resistance.average_s = 1.5 exceeds time.end_time_s = 1")) << w;
}

TEST_F(CaseConfigFiles, OffsetTableHullFromAnAbsolutePath) {
  const fs::path csv = dir_ / "hull.csv";
  WriteText(csv, kOffsets);
  const CaseConfig c = ParseCaseConfig(OffsetCase(csv.string()), "test.toml");
  EXPECT_EQ(c.hull.shape, "offset_table");
  EXPECT_EQ(c.hull.offsets_csv, csv.string());
  const auto hull = MakeHullShape(c.hull);
  EXPECT_EQ(hull->name(), "offset_table");
  EXPECT_DOUBLE_EQ(hull->max_depth_m(), 0.20);
  EXPECT_DOUBLE_EQ(hull->footprint_min_m().x(), -2.0);
  EXPECT_DOUBLE_EQ(hull->footprint_max_m().x(), 2.0);
  EXPECT_DOUBLE_EQ(hull->footprint_max_m().y(), 0.30);
  EXPECT_DOUBLE_EQ(hull->Depth(0.0, 0.0, nullptr), -0.20);
}

TEST_F(CaseConfigFiles, RelativePathsResolveAgainstTheCaseFilesFolder) {
  const fs::path folder = dir_ / "cases";
  WriteText(folder / "tables" / "hull.csv", kOffsets);
  const fs::path case_path = folder / "boat.toml";
  WriteText(case_path, OffsetCase("tables/hull.csv"));
  const CaseConfig c = ReadCaseConfig(case_path.string());
  EXPECT_EQ(c.source_path, case_path.string());
  EXPECT_EQ(fs::path(c.hull.offsets_csv), folder / "tables" / "hull.csv");
  EXPECT_EQ(MakeHullShape(c.hull)->name(), "offset_table");

  // The same case read from another folder fails, naming the resolved path.
  const fs::path other = dir_ / "elsewhere" / "boat.toml";
  WriteText(other, OffsetCase("tables/hull.csv"));
  const std::string e = ErrorOf([&] { ReadCaseConfig(other.string()); });
  EXPECT_TRUE(Contains(e, (dir_ / "elsewhere" / "tables" / "hull.csv").string())) << e;

  // A Gmsh mesh file is resolved the same way (not read by ReadCaseConfig).
  const fs::path gmsh_case = folder / "gmsh.toml";
  WriteText(gmsh_case, std::string("[mesh]\nsource = \"gmsh\"\nfile = \"basin.msh\"\n"
                                   "[hull]\nenabled = false\n") +
                           kTime);
  EXPECT_EQ(fs::path(ReadCaseConfig(gmsh_case.string()).mesh.gmsh.path), folder / "basin.msh");
}

TEST_F(CaseConfigFiles, ErrorsInACaseFileNameTheFile) {
  const fs::path case_path = dir_ / "bad.toml";
  WriteText(case_path, std::string("[flow]\ntheta = 1.5\n") + kTime);
  EXPECT_EQ(ErrorOf([&] { ReadCaseConfig(case_path.string()); }),
            case_path.string() + ": flow.theta = 1.5 is out of range [0.5, 1]");
  WriteText(case_path, std::string("[flow]\ntheta = \n") + kTime);
  const std::string e = ErrorOf([&] { ReadCaseConfig(case_path.string()); });
  EXPECT_EQ(e.rfind(case_path.string() + ":2:", 0), 0u) << e;
  EXPECT_EQ(ErrorOf([&] { ReadCaseConfig((dir_ / "missing.toml").string()); }),
            "cannot read case file '" + (dir_ / "missing.toml").string() + "'");
}

TEST_F(CaseConfigFiles, BadOffsetTableHeaderIsRejectedNamingFileAndLine) {
  const fs::path csv = dir_ / "hull.csv";
  WriteText(csv, "x,b,d\n0,0.1,0.1\n1,0.1,0.1\n");
  EXPECT_EQ(ParseError(OffsetCase(csv.string())),
            "test.toml: hull: " + csv.string() +
                ":1: header must be 'x_m,half_breadth_m,depth_m', found 'x,b,d'");
}

TEST_F(CaseConfigFiles, NonNumericOffsetCellIsRejectedNamingFileLineAndColumn) {
  const fs::path csv = dir_ / "hull.csv";
  WriteText(csv, "x_m,half_breadth_m,depth_m\n0,0.1,0.1\n0.5,abc,0.2\n1,0.1,0.1\n");
  EXPECT_EQ(ParseError(OffsetCase(csv.string())),
            "test.toml: hull: " + csv.string() + ":3: column 2 = 'abc' is not a number");
  WriteText(csv, "x_m,half_breadth_m,depth_m\n0,0.1,0.1\n\n1,0.1,0.1m\n");
  EXPECT_EQ(ParseError(OffsetCase(csv.string())),
            "test.toml: hull: " + csv.string() + ":4: column 3 = '0.1m' is not a number");
  WriteText(csv, "x_m,half_breadth_m,depth_m\n0,0.1,0.1\n1,0.1\n");
  EXPECT_EQ(ParseError(OffsetCase(csv.string())),
            "test.toml: hull: " + csv.string() + ":3: expected 3 columns");
}

TEST_F(CaseConfigFiles, NonMonotoneOffsetStationsAreRejectedNamingTheFile) {
  const fs::path csv = dir_ / "hull.csv";
  WriteText(csv, "x_m,half_breadth_m,depth_m\n0,0.1,0.1\n1,0.2,0.1\n0.5,0.1,0.1\n");
  const std::string e = ParseError(OffsetCase(csv.string()));
  EXPECT_EQ(e.rfind("test.toml: hull: " + csv.string() + ":", 0), 0u) << e;
  EXPECT_TRUE(Contains(e, "x_m = 0.5")) << e;
  EXPECT_TRUE(Contains(e, "1")) << e;
}

TEST_F(CaseConfigFiles, NonMonotoneOffsetStationsNameTheLine) {
  const fs::path csv = dir_ / "hull.csv";
  WriteText(csv, "x_m,half_breadth_m,depth_m\n0,0.1,0.1\n1,0.2,0.1\n0.5,0.1,0.1\n");
  const std::string e = ParseError(OffsetCase(csv.string()));
  EXPECT_TRUE(Contains(e, csv.string() + ":4:")) << e;
}

TEST_F(CaseConfigFiles, MissingOffsetTableIsRejectedNamingIt) {
  const fs::path csv = dir_ / "nowhere.csv";
  EXPECT_EQ(ParseError(OffsetCase(csv.string())),
            "test.toml: hull: cannot read offset table '" + csv.string() + "'");
  // Without a hull the table is not read.
  EXPECT_NO_THROW(ParseCaseConfig(
      std::string("[hull]\nenabled = false\nshape = \"offset_table\"\noffsets_csv = \"") +
          csv.string() + "\"\n" + kTime,
      "test.toml"));
}

}  // namespace
}  // namespace rowflow
