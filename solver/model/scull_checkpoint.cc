#include "solver/model/scull_checkpoint.h"

#include <fmt/format.h>

#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "solver/io/atomic_file.h"

namespace rowflow {

namespace {

constexpr char kMagic[] = "rowflow scull checkpoint v1\n";

class Writer {
 public:
  template <typename T>
  void Pod(const T& v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <typename T>
  void Vector(const std::vector<T>& v) {
    Pod<int64_t>(static_cast<int64_t>(v.size()));
    out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void Matrix(const Eigen::MatrixXd& m) {
    Pod<int64_t>(m.rows());
    Pod<int64_t>(m.cols());
    out_.append(reinterpret_cast<const char*>(m.data()), m.size() * sizeof(double));
  }
  void Wrench(const rowflow::Wrench& w) {
    Pod(w.force_N.x());
    Pod(w.force_N.y());
    Pod(w.moment_Nm);
  }
  std::string out_;
};

class Reader {
 public:
  Reader(std::string data, std::string path) : data_(std::move(data)), path_(std::move(path)) {}
  void Bytes(void* dst, size_t n) {
    if (pos_ + n > data_.size())
      throw std::runtime_error(fmt::format("{}: truncated checkpoint (needs {} bytes at offset {}, "
                                           "file has {})",
                                           path_, n, pos_, data_.size()));
    std::memcpy(dst, data_.data() + pos_, n);
    pos_ += n;
  }
  template <typename T>
  T Pod() {
    T v;
    Bytes(&v, sizeof(T));
    return v;
  }
  int64_t Length() {
    const int64_t n = Pod<int64_t>();
    if (n < 0 || static_cast<uint64_t>(n) > data_.size())
      throw std::runtime_error(fmt::format("{}: corrupt checkpoint (length {} at offset {})",
                                           path_, n, pos_ - sizeof(int64_t)));
    return n;
  }
  template <typename T>
  std::vector<T> Vector() {
    std::vector<T> v(static_cast<size_t>(Length()));
    Bytes(v.data(), v.size() * sizeof(T));
    return v;
  }
  Eigen::MatrixXd Matrix() {
    const int64_t r = Length(), c = Length();
    Eigen::MatrixXd m(r, c);
    Bytes(m.data(), m.size() * sizeof(double));
    return m;
  }
  Eigen::VectorXd Column() {
    const std::vector<double> v = Vector<double>();
    return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  }
  rowflow::Wrench Wrench() {
    rowflow::Wrench w;
    w.force_N.x() = Pod<double>();
    w.force_N.y() = Pod<double>();
    w.moment_Nm = Pod<double>();
    return w;
  }
  bool at_end() const { return pos_ == data_.size(); }

 private:
  std::string data_, path_;
  size_t pos_ = 0;
};

std::vector<double> ToStd(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

// What the checkpoint must share with the model that reads it.
struct Compatibility {
  int32_t flow_mode = 0, cells = 0, edges = 0, layers = 0, rowers = 0;
  double dt_s = 0.0;
};

Compatibility CompatibilityOf(const ScullModel& model) {
  Compatibility c;
  c.flow_mode = model.has_flow() ? 1 : 0;
  if (model.has_flow()) {
    c.cells = model.flow_case()->mesh().num_cells();
    c.edges = model.flow_case()->mesh().num_edges();
    c.layers = model.config().flow.num_layers;
  }
  c.rowers = model.crew().num_rowers();
  c.dt_s = model.dt_s();
  return c;
}

}  // namespace

void WriteScullCheckpoint(const std::filesystem::path& path, const ScullModel& model,
                          const ScullState& s) {
  Writer w;
  w.out_ = kMagic;
  const Compatibility c = CompatibilityOf(model);
  w.Pod(c.flow_mode);
  w.Pod(c.cells);
  w.Pod(c.edges);
  w.Pod(c.layers);
  w.Pod(c.rowers);
  w.Pod(c.dt_s);
  w.Pod<int64_t>(s.step);
  w.Pod(s.time_s);
  for (int k = 0; k < 3; ++k) w.Pod(s.q_old[k]);
  for (int k = 0; k < 3; ++k) w.Pod(s.q[k]);
  w.Wrench(s.flow_wrench);
  w.Wrench(s.flow_wrench_old);
  w.Pod(s.wetted_area_m2);
  w.Pod(s.frame_velocity_m_s);
  w.Pod(s.flow.time_s);
  w.Vector(ToStd(s.flow.head_m));
  w.Vector(ToStd(s.flow.eta_m));
  w.Vector(ToStd(s.flow.lambda_m2_s2));
  w.Matrix(s.flow.u_m_s);
  w.Matrix(s.flow.w_m_s);
  w.Pod<int32_t>(s.hull.samples_per_cell);
  w.Vector(s.hull.cells);
  w.Vector(s.hull.slot_of_cell);
  w.Vector(s.hull.psi_m);
  w.Vector(s.hull.grad_psi);
  w.Vector(s.hull.points_m);
  w.Vector(s.contact_carried);
  io::WriteFileAtomically(path, w.out_);
}

ScullState ReadScullCheckpoint(const std::filesystem::path& path, const ScullModel& model) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open the checkpoint", path.string()));
  std::ostringstream buf;
  buf << in.rdbuf();
  std::string data = buf.str();
  const size_t magic_len = sizeof(kMagic) - 1;
  if (data.compare(0, magic_len, kMagic) != 0)
    throw std::runtime_error(
        fmt::format("{}: not a rowflow scull checkpoint (v1)", path.string()));
  Reader r(data.substr(magic_len), path.string());
  Compatibility c;
  c.flow_mode = r.Pod<int32_t>();
  c.cells = r.Pod<int32_t>();
  c.edges = r.Pod<int32_t>();
  c.layers = r.Pod<int32_t>();
  c.rowers = r.Pod<int32_t>();
  c.dt_s = r.Pod<double>();
  const Compatibility m = CompatibilityOf(model);
  auto mismatch = [&](const char* what, auto file, auto case_value) {
    throw std::runtime_error(fmt::format("{}: checkpoint has {} = {}, the case has {}",
                                         path.string(), what, file, case_value));
  };
  if (c.flow_mode != m.flow_mode)
    mismatch("flow mode", c.flow_mode ? "flow" : "surge_only", m.flow_mode ? "flow" : "surge_only");
  if (c.cells != m.cells) mismatch("cells", c.cells, m.cells);
  if (c.edges != m.edges) mismatch("edges", c.edges, m.edges);
  if (c.layers != m.layers) mismatch("layers", c.layers, m.layers);
  if (c.rowers != m.rowers) mismatch("rowers", c.rowers, m.rowers);
  if (c.dt_s != m.dt_s) mismatch("time step (s)", c.dt_s, m.dt_s);
  ScullState s;
  s.step = static_cast<int>(r.Pod<int64_t>());
  s.time_s = r.Pod<double>();
  for (int k = 0; k < 3; ++k) s.q_old[k] = r.Pod<double>();
  for (int k = 0; k < 3; ++k) s.q[k] = r.Pod<double>();
  s.flow_wrench = r.Wrench();
  s.flow_wrench_old = r.Wrench();
  s.wetted_area_m2 = r.Pod<double>();
  s.frame_velocity_m_s = r.Pod<double>();
  s.flow.time_s = r.Pod<double>();
  s.flow.head_m = r.Column();
  s.flow.eta_m = r.Column();
  s.flow.lambda_m2_s2 = r.Column();
  s.flow.u_m_s = r.Matrix();
  s.flow.w_m_s = r.Matrix();
  s.hull.samples_per_cell = r.Pod<int32_t>();
  s.hull.cells = r.Vector<int>();
  s.hull.slot_of_cell = r.Vector<int>();
  s.hull.psi_m = r.Vector<double>();
  s.hull.grad_psi = r.Vector<Eigen::Vector2d>();
  s.hull.points_m = r.Vector<Eigen::Vector2d>();
  s.contact_carried = r.Vector<double>();
  s.dt_s = c.dt_s;  // the compatibility block's: the step that produced it
  if (!r.at_end())
    throw std::runtime_error(fmt::format("{}: trailing bytes after the checkpoint", path.string()));
  if (m.flow_mode && (s.flow.head_m.size() != m.cells || s.flow.u_m_s.cols() != m.edges))
    throw std::runtime_error(
        fmt::format("{}: flow field sizes do not match the mesh", path.string()));
  return s;
}

}  // namespace rowflow
