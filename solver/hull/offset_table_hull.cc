#include "solver/hull/offset_table_hull.h"


#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace rowflow {

OffsetTableHull::OffsetTableHull(std::vector<Station> stations, std::string source)
    : stations_(std::move(stations)) {
  if (stations_.size() < 2)
    throw std::invalid_argument(fmt::format("{}: an offset table needs at least 2 stations", source));
  for (size_t i = 0; i < stations_.size(); ++i) {
    const Station& s = stations_[i];
    if (i > 0 && !(s.x_m > stations_[i - 1].x_m))
      throw std::invalid_argument(fmt::format(
          "{}: station {} has x_m = {} not above the previous station's {}", source, i, s.x_m,
          stations_[i - 1].x_m));
    if (!(s.half_breadth_m >= 0 && s.depth_m >= 0))
      throw std::invalid_argument(fmt::format(
          "{}: station {} has half_breadth_m = {}, depth_m = {} (both must be >= 0)", source, i,
          s.half_breadth_m, s.depth_m));
    max_half_breadth_m_ = std::max(max_half_breadth_m_, s.half_breadth_m);
    max_depth_m_ = std::max(max_depth_m_, s.depth_m);
  }
  if (!(max_half_breadth_m_ > 0 && max_depth_m_ > 0))
    throw std::invalid_argument(fmt::format("{}: every station has zero breadth or depth", source));
}

OffsetTableHull OffsetTableHull::FromCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(fmt::format("cannot read offset table '{}'", path));
  std::string line;
  std::getline(in, line);
  line.erase(std::remove_if(line.begin(), line.end(), ::isspace), line.end());
  if (line != "x_m,half_breadth_m,depth_m")
    throw std::invalid_argument(fmt::format(
        "{}:1: header must be 'x_m,half_breadth_m,depth_m', found '{}'", path, line));
  std::vector<Station> st;
  int lineno = 1, previous_line = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::stringstream ss(line);
    std::string cell;
    double v[3];
    for (int c = 0; c < 3; ++c) {
      if (!std::getline(ss, cell, ','))
        throw std::invalid_argument(fmt::format("{}:{}: expected 3 columns", path, lineno));
      try {
        size_t used = 0;
        v[c] = std::stod(cell, &used);
        if (cell.find_first_not_of(" \t\r", used) != std::string::npos) throw std::invalid_argument("");
      } catch (const std::exception&) {
        throw std::invalid_argument(
            fmt::format("{}:{}: column {} = '{}' is not a number", path, lineno, c + 1, cell));
      }
    }
    if (std::getline(ss, cell, ',') && cell.find_first_not_of(" \t\r") != std::string::npos)
      throw std::invalid_argument(fmt::format(
          "{}:{}: expected 3 columns (x_m, half_breadth_m, depth_m), found more: '{}'", path,
          lineno, line));
    if (!st.empty() && !(v[0] > st.back().x_m))
      throw std::invalid_argument(fmt::format(
          "{}:{}: x_m = {} is not above the previous station's x_m = {} (line {})", path, lineno,
          v[0], st.back().x_m, previous_line));
    if (!(v[1] >= 0 && v[2] >= 0))
      throw std::invalid_argument(fmt::format(
          "{}:{}: half_breadth_m = {} and depth_m = {} must both be >= 0", path, lineno, v[1], v[2]));
    st.push_back({v[0], v[1], v[2]});
    previous_line = lineno;
  }
  return OffsetTableHull(std::move(st), path);
}

Eigen::Vector2d OffsetTableHull::footprint_min_m() const {
  return {stations_.front().x_m, -max_half_breadth_m_};
}
Eigen::Vector2d OffsetTableHull::footprint_max_m() const {
  return {stations_.back().x_m, max_half_breadth_m_};
}

template <typename T>
T OffsetTableHull::DepthT(const T& x, const T& y, T* gx, T* gy) const {
  using std::abs;
  using std::max;
  using std::sqrt;
  if (gx) *gx = *gy = T(0.0);
  if (x <= stations_.front().x_m || x >= stations_.back().x_m) return T(0.0);
  const auto it = std::upper_bound(stations_.begin(), stations_.end(), x,
                                   [](const T& v, const Station& s) { return v < s.x_m; });
  const Station& hi = *it;
  const Station& lo = *(it - 1);
  const T w = (x - lo.x_m) / (hi.x_m - lo.x_m);
  const T b = lo.half_breadth_m + w * (hi.half_breadth_m - lo.half_breadth_m);
  const T d = lo.depth_m + w * (hi.depth_m - lo.depth_m);
  if (b <= 0.0 || abs(y) >= b) return T(0.0);
  const double db = (hi.half_breadth_m - lo.half_breadth_m) / (hi.x_m - lo.x_m);
  const double dd = (hi.depth_m - lo.depth_m) / (hi.x_m - lo.x_m);
  const T s = 1.0 - (y / b) * (y / b);
  const T root = sqrt(s);
  if (gx) {
    const T r = max(root, T(1e-3));
    // d/dx [-d sqrt(1 - y^2/b^2)] = -dd root - d (y^2 / b^3) db / root
    *gx = -dd * root - d * (y * y / (b * b * b)) * db / r;
    *gy = d * y / (b * b * r);
  }
  return -d * root;
}

template double OffsetTableHull::DepthT<double>(const double&, const double&, double*, double*) const;
template DepthJet OffsetTableHull::DepthT<DepthJet>(const DepthJet&, const DepthJet&, DepthJet*,
                                          DepthJet*) const;

}  // namespace rowflow
