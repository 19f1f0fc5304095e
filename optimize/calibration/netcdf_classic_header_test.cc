// The classic-header bounds check (optimize/calibration/netcdf_classic_header.h):
// files NetCDF-C writes in each classic format pass; the same files with a
// count, a name length or an attribute's length raised past the file's end,
// or truncated inside the header, are refused naming the byte; NetCDF-4 files
// are left to the library.
#include "optimize/calibration/netcdf_classic_header.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netcdf.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace rowflow::calibration {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class ClassicHeaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rowflow_classic_header_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A small frames-like file in the format `mode` (NC_CLASSIC_MODEL,
  // NC_64BIT_OFFSET, NC_64BIT_DATA, NC_NETCDF4): dimensions, a text and a
  // numeric attribute on the file and on a variable, and its values.
  fs::path Write(const std::string& name, int mode) {
    const fs::path p = dir_ / name;
    int id = -1, t = -1, x = -1, v = -1;
    EXPECT_EQ(nc_create(p.c_str(), NC_CLOBBER | mode, &id), NC_NOERR);
    EXPECT_EQ(nc_def_dim(id, "time", 3, &t), NC_NOERR);
    EXPECT_EQ(nc_def_dim(id, "x", 5, &x), NC_NOERR);
    EXPECT_EQ(nc_put_att_text(id, NC_GLOBAL, "frame", 11, "earth_fixed"), NC_NOERR);
    const int dims[2] = {t, x};
    EXPECT_EQ(nc_def_var(id, "eta", NC_DOUBLE, 2, dims, &v), NC_NOERR);
    EXPECT_EQ(nc_put_att_text(id, v, "units", 1, "m"), NC_NOERR);
    const double fill = -999.0;
    EXPECT_EQ(nc_put_att_double(id, v, "missing_value", NC_DOUBLE, 1, &fill), NC_NOERR);
    EXPECT_EQ(nc_enddef(id), NC_NOERR);
    std::vector<double> values(15, 0.25);
    EXPECT_EQ(nc_put_var_double(id, v, values.data()), NC_NOERR);
    EXPECT_EQ(nc_close(id), NC_NOERR);
    return p;
  }
  static std::vector<unsigned char> Bytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  fs::path Save(const std::string& name, const std::vector<unsigned char>& bytes) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    return p;
  }
  // The offset of `text` in `bytes` (the test's files hold each name once).
  static size_t Find(const std::vector<unsigned char>& bytes, const std::string& text) {
    const std::string s(bytes.begin(), bytes.end());
    const size_t at = s.find(text);
    EXPECT_NE(at, std::string::npos) << text;
    return at;
  }
  // Writes `value` big-endian in the `width` bytes at `at`.
  static void Put(std::vector<unsigned char>* bytes, size_t at, uint64_t value, int width) {
    for (int k = width - 1; k >= 0; --k, value >>= 8) (*bytes)[at + k] = static_cast<unsigned char>(value & 0xff);
  }
  fs::path dir_;
};

TEST_F(ClassicHeaderTest, FilesTheLibraryWritesPassInEveryClassicFormat) {
  for (const auto& [name, mode] : std::vector<std::pair<std::string, int>>{
           {"cdf1.nc", NC_CLASSIC_MODEL}, {"cdf2.nc", NC_64BIT_OFFSET}, {"cdf5.nc", NC_64BIT_DATA}})
    EXPECT_EQ(ClassicHeaderError(Write(name, mode)), "") << name;
  EXPECT_EQ(ClassicHeaderError(Write("nc4.nc", NC_NETCDF4)), "") << "NetCDF-4 is the library's to check";
  EXPECT_EQ(ClassicHeaderError(dir_ / "absent.nc"), "");
}

// The attribute "frame": its value's length (the count before "earth_fixed")
// raised to 2^31 - 1 makes NetCDF-C allocate 2 GB; the check refuses it.
TEST_F(ClassicHeaderTest, AnAttributeLongerThanTheFileIsRefusedNamingIt) {
  for (const auto& [name, mode, width] : std::vector<std::tuple<std::string, int, int>>{
           {"cdf1.nc", NC_CLASSIC_MODEL, 4}, {"cdf5.nc", NC_64BIT_DATA, 8}}) {
    std::vector<unsigned char> b = Bytes(Write(name, mode));
    Put(&b, Find(b, "earth_fixed") - width, 0x7fffffff, width);
    const std::string e = ClassicHeaderError(Save("long_" + name, b));
    EXPECT_THAT(e, HasSubstr("attribute 'frame' of the file declares 2147483647 values of 1 byte(s)")) << name;
    EXPECT_THAT(e, HasSubstr("past the file's end")) << name;
  }
}

TEST_F(ClassicHeaderTest, CountsAndNamesBeyondTheFileAreRefused) {
  const std::vector<unsigned char> good = Bytes(Write("cdf1.nc", NC_CLASSIC_MODEL));
  // The dimension list's count (after magic, numrecs and the tag).
  std::vector<unsigned char> b = good;
  Put(&b, 12, 1000000000, 4);
  EXPECT_THAT(ClassicHeaderError(Save("dims.nc", b)),
              HasSubstr("the dimension list declares 1000000000 entries at byte 16"));
  // The name "time" said to be 200 bytes long (the walk then reads garbage
  // and fails further on), then 100000 (beyond NetCDF's limit).
  b = good;
  Put(&b, Find(b, "time") - 4, 200, 4);
  EXPECT_THAT(ClassicHeaderError(Save("name.nc", b)), HasSubstr("NetCDF header: "));
  Put(&b, Find(b, "time") - 4, 100000, 4);
  EXPECT_THAT(ClassicHeaderError(Save("name2.nc", b)), HasSubstr("has a name of 100000 bytes"));
  // A variable naming a dimension that is not declared.
  b = good;
  const size_t eta = Find(b, "eta");
  Put(&b, eta + 4 + 4, 7, 4);  // past the name (padded to 4) and the rank: the first dimension id
  EXPECT_THAT(ClassicHeaderError(Save("dimid.nc", b)), HasSubstr("variable 'eta' names dimension 7, of 2 declared"));
  // A wrong tag and a truncated header.
  b = good;
  Put(&b, 8, 0x0B, 4);
  EXPECT_THAT(ClassicHeaderError(Save("tag.nc", b)), HasSubstr("has tag 0xb (expected 0xa"));
  b.assign(good.begin(), good.begin() + static_cast<long>(Find(good, "units")));
  EXPECT_THAT(ClassicHeaderError(Save("cut.nc", b)),
              HasSubstr("the attribute list of variable 'eta' declares 2 entries at byte 116, more than the file's "
                        "remaining 4 bytes can hold"));
  b = good;
  b[3] = 3;
  EXPECT_THAT(ClassicHeaderError(Save("v3.nc", b)), HasSubstr("classic format version 3 (allowed 1, 2 or 5)"));
}

}  // namespace
}  // namespace rowflow::calibration
