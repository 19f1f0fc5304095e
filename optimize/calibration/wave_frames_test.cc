// Wave frames in NetCDF (optimize/calibration/wave_frames.h): a round trip
// bit for bit, another layout read through the name mapping, and every
// validation failure named by file, variable and index.
#include "optimize/calibration/wave_frames.h"

#include <gtest/gtest.h>
#include <netcdf.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>

namespace rowflow::calibration {
namespace {

namespace fs = std::filesystem;

class WaveFramesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rowflow_wave_frames_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// Three frames of 4 x 5 pixels with a masked patch and an uncertainty.
WaveFrames Sample() {
  WaveFrames f;
  f.frame = "earth_fixed";
  f.time_s = {0.0, 0.1, 0.2};
  f.y_m = {-0.3, -0.1, 0.1, 0.3};
  f.x_m = {1.0, 1.25, 1.5, 1.75, 2.0};
  f.standard_deviation_m = 0.002;
  for (size_t t = 0; t < f.nt(); ++t)
    for (size_t j = 0; j < f.ny(); ++j)
      for (size_t i = 0; i < f.nx(); ++i)
        f.eta_m.push_back(0.01 * std::sin(3.0 * f.x_m[i] - 2.0 * f.time_s[t]) * std::cos(f.y_m[j]) + 1e-17 * t);
  f.eta_m[(1 * 4 + 2) * 5 + 3] = std::numeric_limits<double>::quiet_NaN();
  f.eta_m[(2 * 4 + 0) * 5 + 0] = std::numeric_limits<double>::quiet_NaN();
  return f;
}

TEST_F(WaveFramesTest, RoundTripsBitForBitWithMissingPixels) {
  const WaveFrames f = Sample();
  const fs::path p = dir_ / "frames.nc";
  WriteWaveFrames(p, f);
  const WaveFrames r = ReadWaveFrames(p);
  EXPECT_EQ(r.frame, "earth_fixed");
  EXPECT_EQ(r.time_s, f.time_s);
  EXPECT_EQ(r.x_m, f.x_m);
  EXPECT_EQ(r.y_m, f.y_m);
  EXPECT_EQ(r.standard_deviation_m, 0.002);
  ASSERT_EQ(r.eta_m.size(), f.eta_m.size());
  for (size_t k = 0; k < f.eta_m.size(); ++k) {
    if (std::isnan(f.eta_m[k])) {
      EXPECT_TRUE(std::isnan(r.eta_m[k])) << k;
    } else {
      EXPECT_EQ(r.eta_m[k], f.eta_m[k]) << k;
    }
  }
  EXPECT_EQ(r.ValidPixels(0), 20u);
  EXPECT_EQ(r.ValidPixels(1), 19u);
  EXPECT_EQ(r.ValidPixels(2), 19u);
  // No temporary left beside it.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

// A file written directly with the NetCDF library in another layout.
struct Layout {
  std::string time = "t", x = "X", y = "Y", eta = "Z";
  std::string time_units = "seconds", length_units = "meters", eta_units = "m";
  std::string frame = "";  // none
  bool eta_dims_txy = false;  // (time, x, y): wrong order
  std::vector<double> time_values = {0.0, 0.04, 0.08};
  std::function<void(std::vector<float>&)> edit;  // on the elevation values
};

void WriteLayout(const fs::path& p, const Layout& l) {
  int id, dt, dx, dy, vt, vx, vy, ve;
  ASSERT_EQ(nc_create(p.c_str(), NC_CLOBBER, &id), NC_NOERR);
  const size_t nt = l.time_values.size(), nx = 3, ny = 2;
  nc_def_dim(id, l.time.c_str(), nt, &dt);
  nc_def_dim(id, l.y.c_str(), ny, &dy);
  nc_def_dim(id, l.x.c_str(), nx, &dx);
  nc_def_var(id, l.time.c_str(), NC_DOUBLE, 1, &dt, &vt);
  nc_def_var(id, l.x.c_str(), NC_DOUBLE, 1, &dx, &vx);
  nc_def_var(id, l.y.c_str(), NC_DOUBLE, 1, &dy, &vy);
  const int dims[3] = {dt, l.eta_dims_txy ? dx : dy, l.eta_dims_txy ? dy : dx};
  nc_def_var(id, l.eta.c_str(), NC_FLOAT, 3, dims, &ve);
  nc_put_att_text(id, vt, "units", l.time_units.size(), l.time_units.c_str());
  nc_put_att_text(id, vx, "units", l.length_units.size(), l.length_units.c_str());
  nc_put_att_text(id, vy, "units", l.length_units.size(), l.length_units.c_str());
  nc_put_att_text(id, ve, "units", l.eta_units.size(), l.eta_units.c_str());
  const float missing = -9999.0f;
  nc_put_att_float(id, ve, "missing_value", NC_FLOAT, 1, &missing);
  if (!l.frame.empty()) nc_put_att_text(id, NC_GLOBAL, "reference_frame", l.frame.size(), l.frame.c_str());
  nc_enddef(id);
  const double x[3] = {0.0, 0.5, 1.0}, y[2] = {-1.0, 1.0};
  nc_put_var_double(id, vt, l.time_values.data());
  nc_put_var_double(id, vx, x);
  nc_put_var_double(id, vy, y);
  std::vector<float> eta(nt * nx * ny);
  for (size_t k = 0; k < eta.size(); ++k) eta[k] = 0.001f * static_cast<float>(k);
  eta[4] = missing;
  if (l.edit) l.edit(eta);
  nc_put_var_float(id, ve, eta.data());
  ASSERT_EQ(nc_close(id), NC_NOERR);
}

WaveFrameNames LayoutNames() {
  WaveFrameNames n;
  n.time = "t";
  n.x = "X";
  n.y = "Y";
  n.elevation = "Z";
  n.frame_attribute = "reference_frame";
  n.frame_default = "boat_fixed";
  return n;
}

TEST_F(WaveFramesTest, ReadsAnotherLayoutThroughTheNameMapping) {
  const fs::path p = dir_ / "wass.nc";
  WriteLayout(p, Layout{});
  const WaveFrames f = ReadWaveFrames(p, LayoutNames());
  EXPECT_EQ(f.frame, "boat_fixed");  // no attribute: the default
  EXPECT_EQ(f.nt(), 3u);
  EXPECT_EQ(f.nx(), 3u);
  EXPECT_EQ(f.ny(), 2u);
  EXPECT_TRUE(std::isnan(f.eta(0, 1, 1)));  // missing_value
  EXPECT_FLOAT_EQ(static_cast<float>(f.eta(1, 0, 2)), 0.008f);
  EXPECT_EQ(f.ValidPixels(0), 5u);
  Layout with_frame;
  with_frame.frame = "earth_fixed";
  WriteLayout(p, with_frame);
  EXPECT_EQ(ReadWaveFrames(p, LayoutNames()).frame, "earth_fixed");
}

// The message of ReadWaveFrames on a file of layout `l` with `names`.
std::string ErrorOf(const fs::path& p, const Layout& l, const WaveFrameNames& names) {
  WriteLayout(p, l);
  try {
    ReadWaveFrames(p, names);
  } catch (const WaveDataError& e) {
    return e.what();
  }
  return "(no error)";
}

void ExpectNames(const std::string& message, const std::vector<std::string>& parts) {
  for (const std::string& s : parts) EXPECT_NE(message.find(s), std::string::npos) << "\"" << s << "\" in: " << message;
}

TEST_F(WaveFramesTest, NamesTheFileVariableAndIndexOfEveryFault) {
  const fs::path p = dir_ / "bad.nc";
  const std::string file = p.string();
  {
    WaveFrameNames n = LayoutNames();
    n.elevation = "height";
    ExpectNames(ErrorOf(p, Layout{}, n), {file, "variable \"height\" (elevation) is missing", "data.names.elevation"});
  }
  {
    Layout l;
    l.time_values = {0.0, 0.04, 0.04};
    ExpectNames(ErrorOf(p, l, LayoutNames()), {file, "\"t\" (time) is not strictly increasing at index 2"});
  }
  {
    Layout l;
    l.time_units = "ms";
    ExpectNames(ErrorOf(p, l, LayoutNames()), {file, "\"t\" (time) has units \"ms\", expected seconds"});
  }
  {
    Layout l;
    l.eta_units = "cm";
    ExpectNames(ErrorOf(p, l, LayoutNames()), {file, "\"Z\" (elevation) has units \"cm\""});
  }
  {
    Layout l;
    l.eta_dims_txy = true;
    ExpectNames(ErrorOf(p, l, LayoutNames()),
                {file, "\"Z\" (elevation) has dimensions (t, X, Y) of sizes (3, 3, 2), expected (t, Y, X)"});
  }
  {
    Layout l;
    l.edit = [](std::vector<float>& eta) {
      for (size_t k = 6; k < 12; ++k) eta[k] = -9999.0f;
    };
    ExpectNames(ErrorOf(p, l, LayoutNames()), {file, "\"Z\" has no valid pixel in frame 1 (time 0.04 s)"});
  }
  {
    Layout l;
    l.edit = [](std::vector<float>& eta) { eta[13] = std::numeric_limits<float>::infinity(); };
    ExpectNames(ErrorOf(p, l, LayoutNames()), {file, "\"Z\" is infinite at index (2, 0, 1)"});
  }
  {
    Layout l;
    l.frame = "ship";
    ExpectNames(ErrorOf(p, l, LayoutNames()), {file, "\"reference_frame\" = \"ship\" is not one of"});
  }
  {
    WaveFrameNames n = LayoutNames();
    n.frame_default.clear();
    ExpectNames(ErrorOf(p, Layout{}, n), {file, "global attribute \"reference_frame\"", "is missing"});
  }
  {
    const fs::path text = dir_ / "not.nc";
    std::FILE* fp = std::fopen(text.c_str(), "w");
    std::fputs("time,eta\n", fp);
    std::fclose(fp);
    try {
      ReadWaveFrames(text);
      ADD_FAILURE() << "read a text file";
    } catch (const WaveDataError& e) {
      ExpectNames(e.what(), {text.string(), "cannot open as NetCDF"});
    }
  }
}

TEST_F(WaveFramesTest, WritingBadFramesLeavesNothing) {
  WaveFrames f = Sample();
  f.eta_m.pop_back();
  const fs::path p = dir_ / "bad.nc";
  EXPECT_THROW(WriteWaveFrames(p, f), WaveDataError);
  f = Sample();
  f.frame = "ship";
  EXPECT_THROW(WriteWaveFrames(p, f), WaveDataError);
  EXPECT_THROW(WriteWaveFrames(dir_ / "missing_dir" / "f.nc", Sample()), WaveDataError);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 0);
}

}  // namespace
}  // namespace rowflow::calibration
