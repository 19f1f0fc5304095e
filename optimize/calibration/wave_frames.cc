#include "optimize/calibration/wave_frames.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <netcdf.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "optimize/calibration/netcdf_classic_header.h"
#include "solver/io/memory_use.h"

namespace rowflow::calibration {

namespace {

const char* const kFrames[] = {"earth_fixed", "boat_fixed"};

// The system's error behind a failed NetCDF call, when there is one: HDF5
// reports a failed write(2) (a full disk, an I/O error) as NetCDF's
// "Permission denied" or "HDF error".
std::string SystemCause() { return errno != 0 ? fmt::format("; the system: {}", std::strerror(errno)) : ""; }

// An open NetCDF dataset, closed on scope exit.
class Dataset {
 public:
  Dataset(const std::filesystem::path& path, bool create) : path_(path.string()) {
    errno = 0;
    const int status = create ? nc_create(path_.c_str(), NC_CLOBBER | NC_NETCDF4, &id_)
                              : nc_open(path_.c_str(), NC_NOWRITE, &id_);
    if (status != NC_NOERR)
      throw WaveDataError(fmt::format("{}: cannot {} ({}{})", path_, create ? "create" : "open as NetCDF",
                                      nc_strerror(status), SystemCause()));
  }
  ~Dataset() {
    if (id_ >= 0) nc_close(id_);
  }
  Dataset(const Dataset&) = delete;
  Dataset& operator=(const Dataset&) = delete;
  int id() const { return id_; }
  const std::string& path() const { return path_; }
  void Check(int status, const std::string& what) const {
    if (status != NC_NOERR)
      throw WaveDataError(fmt::format("{}: {}: {}{}", path_, what, nc_strerror(status), SystemCause()));
  }
  void Close() {
    errno = 0;
    const int status = nc_close(id_);
    id_ = -1;
    Check(status, "closing");
  }

 private:
  std::string path_;
  int id_ = -1;
};

// The text attribute `name` of variable `var` (NC_GLOBAL for the file), or
// "" when absent.
std::string TextAttribute(const Dataset& ds, int var, const std::string& name) {
  nc_type type;
  size_t len = 0;
  if (nc_inq_att(ds.id(), var, name.c_str(), &type, &len) != NC_NOERR) return "";
  if (type == NC_STRING) {
    char* value = nullptr;
    ds.Check(nc_get_att_string(ds.id(), var, name.c_str(), &value), "attribute " + name);
    std::string s = value ? value : "";
    nc_free_string(1, &value);
    return s;
  }
  if (type != NC_CHAR) return "";
  std::string s(len, '\0');
  ds.Check(nc_get_att_text(ds.id(), var, name.c_str(), s.data()), "attribute " + name);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

// A numeric attribute as double, if present.
bool NumberAttribute(const Dataset& ds, int var, const char* name, double* value) {
  nc_type type;
  size_t len = 0;
  if (nc_inq_att(ds.id(), var, name, &type, &len) != NC_NOERR || len != 1 || type == NC_CHAR ||
      type == NC_STRING)
    return false;
  return nc_get_att_double(ds.id(), var, name, value) == NC_NOERR;
}

bool IsLengthUnit(const std::string& u) {
  return u == "m" || u == "metre" || u == "metres" || u == "meter" || u == "meters";
}
bool IsTimeUnit(const std::string& u) {
  return u == "s" || u == "second" || u == "seconds" || u == "sec";
}

struct Variable {
  int id = -1;
  std::vector<size_t> shape;
  std::vector<std::string> dims;
};

Variable Inquire(const Dataset& ds, const std::string& name, const char* role) {
  Variable v;
  if (nc_inq_varid(ds.id(), name.c_str(), &v.id) != NC_NOERR)
    throw WaveDataError(fmt::format("{}: variable \"{}\" ({}) is missing (data.names.{} maps the role)",
                                    ds.path(), name, role, role));
  int ndims = 0;
  ds.Check(nc_inq_varndims(ds.id(), v.id, &ndims), "variable " + name);
  std::vector<int> dimids(ndims);
  ds.Check(nc_inq_vardimid(ds.id(), v.id, dimids.data()), "variable " + name);
  for (int d : dimids) {
    char dname[NC_MAX_NAME + 1];
    size_t len = 0;
    ds.Check(nc_inq_dim(ds.id(), d, dname, &len), "dimension of " + name);
    v.dims.emplace_back(dname);
    v.shape.push_back(len);
  }
  return v;
}

// Refuses a variable whose values cannot fit in the memory available: a
// corrupt or foreign header may declare dimensions of any length, and the
// library fills what the file does not hold. Counted at 16 bytes a value:
// the doubles read and the library's conversion buffer.
void CheckValuesFit(const Dataset& ds, const std::string& name, const char* role, const std::vector<size_t>& shape) {
  double values = 1.0;
  for (size_t n : shape) values *= static_cast<double>(n);
  try {
    io::CheckMemoryFits(16.0 * values, fmt::format("{}: variable \"{}\" ({}) of dimensions ({}), {:.4g} values,",
                                                   ds.path(), name, role, fmt::join(shape, ", "), values));
  } catch (const std::invalid_argument& e) {
    throw WaveDataError(e.what());
  }
}

std::vector<double> Coordinate(const Dataset& ds, const std::string& name, const char* role,
                               bool (*unit_ok)(const std::string&), const char* unit) {
  const Variable v = Inquire(ds, name, role);
  if (v.shape.size() != 1)
    throw WaveDataError(fmt::format("{}: variable \"{}\" ({}) has {} dimensions, expected 1", ds.path(),
                                    name, role, v.shape.size()));
  if (v.shape[0] == 0)
    throw WaveDataError(fmt::format("{}: variable \"{}\" ({}) is empty", ds.path(), name, role));
  const std::string units = TextAttribute(ds, v.id, "units");
  if (!unit_ok(units))
    throw WaveDataError(fmt::format("{}: variable \"{}\" ({}) has units \"{}\", expected {}", ds.path(),
                                    name, role, units, unit));
  CheckValuesFit(ds, name, role, v.shape);
  std::vector<double> c(v.shape[0]);
  ds.Check(nc_get_var_double(ds.id(), v.id, c.data()), "reading " + name);
  for (size_t k = 0; k < c.size(); ++k) {
    if (!std::isfinite(c[k]))
      throw WaveDataError(fmt::format("{}: variable \"{}\" ({}) is not finite at index {}", ds.path(), name,
                                      role, k));
    if (k > 0 && !(c[k] > c[k - 1]))
      throw WaveDataError(fmt::format(
          "{}: variable \"{}\" ({}) is not strictly increasing at index {} ({} after {})", ds.path(), name,
          role, k, c[k], c[k - 1]));
  }
  return c;
}

}  // namespace

bool IsKnownFrame(const std::string& frame) {
  return std::find(std::begin(kFrames), std::end(kFrames), frame) != std::end(kFrames);
}

bool WaveFrameNames::IsValid(std::string* error) const {
  for (const auto& [key, value] : {std::pair<const char*, const std::string*>{"time", &time},
                                   {"x", &x},
                                   {"y", &y},
                                   {"elevation", &elevation},
                                   {"frame_attribute", &frame_attribute}})
    if (value->empty()) {
      *error = fmt::format("data.names.{} is empty", key);
      return false;
    }
  if (!frame_default.empty() && !IsKnownFrame(frame_default)) {
    *error = fmt::format("data.names.frame_default = \"{}\" is not one of \"earth_fixed\", \"boat_fixed\"",
                         frame_default);
    return false;
  }
  return true;
}

size_t WaveFrames::ValidPixels(size_t t) const {
  const size_t n = nx() * ny();
  return static_cast<size_t>(
      std::count_if(eta_m.begin() + t * n, eta_m.begin() + (t + 1) * n, [](double e) { return !std::isnan(e); }));
}

WaveFrames ReadWaveFrames(const std::filesystem::path& path, const WaveFrameNames& names) {
  std::string error;
  if (!names.IsValid(&error)) throw WaveDataError(fmt::format("{}: {}", path.string(), error));
  if (const std::string header = ClassicHeaderError(path); !header.empty())
    throw WaveDataError(fmt::format("{}: {}", path.string(), header));
  const Dataset ds(path, false);
  WaveFrames f;
  f.frame = TextAttribute(ds, NC_GLOBAL, names.frame_attribute);
  if (f.frame.empty()) f.frame = names.frame_default;
  if (f.frame.empty())
    throw WaveDataError(fmt::format(
        "{}: global attribute \"{}\" (the frame: \"earth_fixed\" or \"boat_fixed\") is missing; set "
        "data.names.frame_default to assume one",
        ds.path(), names.frame_attribute));
  if (!IsKnownFrame(f.frame))
    throw WaveDataError(fmt::format("{}: global attribute \"{}\" = \"{}\" is not one of \"earth_fixed\", "
                                    "\"boat_fixed\"",
                                    ds.path(), names.frame_attribute, f.frame));
  f.time_s = Coordinate(ds, names.time, "time", IsTimeUnit, "seconds (s)");
  f.x_m = Coordinate(ds, names.x, "x", IsLengthUnit, "metres (m)");
  f.y_m = Coordinate(ds, names.y, "y", IsLengthUnit, "metres (m)");
  const Variable e = Inquire(ds, names.elevation, "elevation");
  const std::vector<size_t> expected = {f.nt(), f.ny(), f.nx()};
  if (e.shape != expected)
    throw WaveDataError(fmt::format(
        "{}: variable \"{}\" (elevation) has dimensions ({}) of sizes ({}), expected ({}, {}, {}) of sizes "
        "({}, {}, {})",
        ds.path(), names.elevation, fmt::join(e.dims, ", "), fmt::join(e.shape, ", "), names.time, names.y,
        names.x, f.nt(), f.ny(), f.nx()));
  const std::string units = TextAttribute(ds, e.id, "units");
  if (!IsLengthUnit(units))
    throw WaveDataError(fmt::format("{}: variable \"{}\" (elevation) has units \"{}\", expected metres (m)",
                                    ds.path(), names.elevation, units));
  CheckValuesFit(ds, names.elevation, "elevation", e.shape);
  f.eta_m.resize(f.nt() * f.ny() * f.nx());
  ds.Check(nc_get_var_double(ds.id(), e.id, f.eta_m.data()), "reading " + names.elevation);
  // Missing pixels: _FillValue (the library's default fill when absent) and
  // missing_value.
  double fill = NC_FILL_DOUBLE, missing = 0.0;
  const bool has_fill = NumberAttribute(ds, e.id, "_FillValue", &fill);
  const bool has_missing = NumberAttribute(ds, e.id, "missing_value", &missing);
  nc_type type;
  ds.Check(nc_inq_vartype(ds.id(), e.id, &type), "type of " + names.elevation);
  if (!has_fill && type == NC_FLOAT) fill = NC_FILL_FLOAT;
  for (double& v : f.eta_m)
    if (v == fill || (has_missing && v == missing)) v = std::numeric_limits<double>::quiet_NaN();
  const size_t n = f.nx() * f.ny();
  for (size_t t = 0; t < f.nt(); ++t) {
    for (size_t p = 0; p < n; ++p) {
      const double v = f.eta_m[t * n + p];
      if (std::isinf(v))
        throw WaveDataError(fmt::format("{}: variable \"{}\" is infinite at index ({}, {}, {})", ds.path(),
                                        names.elevation, t, p / f.nx(), p % f.nx()));
    }
    if (f.ValidPixels(t) == 0)
      throw WaveDataError(fmt::format("{}: variable \"{}\" has no valid pixel in frame {} (time {} s)",
                                      ds.path(), names.elevation, t, f.time_s[t]));
  }
  (void)has_fill;
  double sd = 0.0;
  if (NumberAttribute(ds, e.id, "standard_deviation_m", &sd)) {
    if (!(sd > 0 && std::isfinite(sd)))
      throw WaveDataError(fmt::format("{}: attribute standard_deviation_m = {} of \"{}\" must be positive",
                                      ds.path(), sd, names.elevation));
    f.standard_deviation_m = sd;
  }
  return f;
}

void WriteWaveFrames(const std::filesystem::path& path, const WaveFrames& f) {
  if (!IsKnownFrame(f.frame))
    throw WaveDataError(fmt::format("{}: frame \"{}\" is not one of \"earth_fixed\", \"boat_fixed\"",
                                    path.string(), f.frame));
  if (f.nt() == 0 || f.nx() == 0 || f.ny() == 0 || f.eta_m.size() != f.nt() * f.ny() * f.nx())
    throw WaveDataError(fmt::format("{}: {} values for {} x {} x {} (time, y, x)", path.string(), f.eta_m.size(),
                                    f.nt(), f.ny(), f.nx()));
  const std::filesystem::path tmp = path.string() + fmt::format(".tmp.{}", ::getpid());
  try {
    Dataset ds(tmp, true);
    const int id = ds.id();
    int dt, dy, dx, vt, vy, vx, ve;
    ds.Check(nc_def_dim(id, "time", f.nt(), &dt), "defining time");
    ds.Check(nc_def_dim(id, "y", f.ny(), &dy), "defining y");
    ds.Check(nc_def_dim(id, "x", f.nx(), &dx), "defining x");
    ds.Check(nc_def_var(id, "time", NC_DOUBLE, 1, &dt, &vt), "defining time");
    ds.Check(nc_def_var(id, "y", NC_DOUBLE, 1, &dy, &vy), "defining y");
    ds.Check(nc_def_var(id, "x", NC_DOUBLE, 1, &dx, &vx), "defining x");
    const int dims[3] = {dt, dy, dx};
    ds.Check(nc_def_var(id, "eta", NC_DOUBLE, 3, dims, &ve), "defining eta");
    auto text = [&](int var, const char* name, const std::string& value) {
      ds.Check(nc_put_att_text(id, var, name, value.size(), value.c_str()), std::string("attribute ") + name);
    };
    text(NC_GLOBAL, "Conventions", "CF-1.8");
    text(NC_GLOBAL, "frame", f.frame);
    text(NC_GLOBAL, "source", "rowflow");
    text(vt, "units", "s");
    text(vt, "standard_name", "time");
    text(vx, "units", "m");
    text(vx, "long_name", f.frame == "boat_fixed" ? "x, forward along the track" : "x");
    text(vy, "units", "m");
    text(vy, "long_name", "y");
    text(ve, "units", "m");
    text(ve, "standard_name", "sea_surface_height_above_mean_sea_level");
    const double fill = NC_FILL_DOUBLE;
    ds.Check(nc_def_var_fill(id, ve, 0, &fill), "_FillValue of eta");
    if (f.standard_deviation_m > 0)
      ds.Check(nc_put_att_double(id, ve, "standard_deviation_m", NC_DOUBLE, 1, &f.standard_deviation_m),
               "standard_deviation_m");
    ds.Check(nc_enddef(id), "leaving define mode");
    ds.Check(nc_put_var_double(id, vt, f.time_s.data()), "writing time");
    ds.Check(nc_put_var_double(id, vy, f.y_m.data()), "writing y");
    ds.Check(nc_put_var_double(id, vx, f.x_m.data()), "writing x");
    std::vector<double> values = f.eta_m;
    for (double& v : values)
      if (std::isnan(v)) v = fill;
    ds.Check(nc_put_var_double(id, ve, values.data()), "writing eta");
    ds.Close();
    std::filesystem::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

}  // namespace rowflow::calibration
