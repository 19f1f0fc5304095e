#include "solver/flow/nonhydrostatic_correction.h"

#include <fmt/format.h>

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>

namespace rowflow {

struct NonHydrostaticCorrection::Factor {
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt;
};

namespace {
// Open boundary edges whose circumcentre lies off the edge carry the
// exterior's q = 0 (a zero distance, a right triangle's hypotenuse on the
// boundary, leaves the edge as a wall).
bool CorrectedBoundary(const Mesh& mesh, int j) {
  return mesh.is_boundary_edge(j) && mesh.edge_boundary_kind(j) != BoundaryKind::kWall &&
         mesh.edge_delta_m(j) > 1e-9 * mesh.edge_length_m(j);
}

// Position of entry (row, col) in a compressed column-major matrix.
int EntryIndex(const Eigen::SparseMatrix<double>& a, int row, int col) {
  const int* inner = a.innerIndexPtr();
  const int b = a.outerIndexPtr()[col], e = a.outerIndexPtr()[col + 1];
  const int* it = std::lower_bound(inner + b, inner + e, row);
  return static_cast<int>(it - inner);
}
}  // namespace

NonHydrostaticCorrection::NonHydrostaticCorrection(const Mesh& mesh, const FlowOptions& options,
                                                   const Eigen::VectorXd& area_m2)
    : mesh_(mesh), options_(options), area_(area_m2), num_layers_(options.num_layers),
      factor_(std::make_unique<Factor>()) {
  q_guess_ = Eigen::MatrixXd::Zero(num_layers_ + 1, mesh.num_cells());
  BuildPattern({});
}

void NonHydrostaticCorrection::BuildPattern(const std::vector<int>& hull_cells) {
  const int nl = num_layers_, nc = mesh_.num_cells(), ne = mesh_.num_edges();
  hull_cells_ = hull_cells;
  top_unknown_.assign(nc, -1);
  int n = nc * nl;
  for (int i : hull_cells) top_unknown_[i] = n++;
  // Pattern: within a cell and across an interior edge, unknowns p, p' with
  // |p - p'| <= 1 that exist.
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<size_t>(nc) * (3 * nl + 1) + static_cast<size_t>(ne) * 8 * nl);
  auto add = [&](int a, int b) {
    if (a >= 0 && b >= 0) t.emplace_back(a, b, 0.0);
  };
  for (int i = 0; i < nc; ++i)
    for (int p = 0; p <= nl; ++p)
      for (int p2 = std::max(0, p - 1); p2 <= std::min(nl, p + 1); ++p2) add(Unknown(p, i), Unknown(p2, i));
  for (int j = 0; j < ne; ++j) {
    if (mesh_.is_boundary_edge(j)) continue;
    const int l = mesh_.edge_cells(j)[0], r = mesh_.edge_cells(j)[1];
    for (int p = 0; p <= nl; ++p)
      for (int p2 = std::max(0, p - 1); p2 <= std::min(nl, p + 1); ++p2) {
        add(Unknown(p, l), Unknown(p2, r));
        add(Unknown(p2, r), Unknown(p, l));
      }
  }
  s_.resize(n, n);
  s_.setFromTriplets(t.begin(), t.end());
  s_.makeCompressed();
  auto entry = [&](int a, int b) { return a >= 0 && b >= 0 ? EntryIndex(s_, a, b) : -1; };
  edge_entries_.assign(static_cast<size_t>(ne) * nl, {});
  cell_entries_.assign(static_cast<size_t>(nc) * nl, {});
  diagonal_entries_.resize(n);
  for (int u = 0; u < n; ++u) diagonal_entries_[u] = EntryIndex(s_, u, u);
  for (int i = 0; i < nc; ++i)
    for (int k = 0; k < nl; ++k) {
      const int a = Unknown(k, i), b = Unknown(k + 1, i);
      cell_entries_[i * nl + k] = {entry(a, a), entry(a, b), entry(b, a), entry(b, b)};
    }
  for (int j = 0; j < ne; ++j) {
    if (mesh_.is_boundary_edge(j)) continue;
    const int l = mesh_.edge_cells(j)[0], r = mesh_.edge_cells(j)[1];
    for (int k = 0; k < nl; ++k) {
      const int u4[4] = {Unknown(k, l), Unknown(k + 1, l), Unknown(k, r), Unknown(k + 1, r)};
      auto& e = edge_entries_[static_cast<size_t>(j) * nl + k];
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) e[4 * a + b] = entry(u4[a], u4[b]);
    }
  }
  factor_->ldlt.analyzePattern(s_);
  ++pattern_analyses_;
  factor_valid_ = false;
}

NonHydrostaticCorrection::~NonHydrostaticCorrection() = default;

Eigen::MatrixXd NonHydrostaticCorrection::LayerDivergence(const Eigen::MatrixXd& dz_edge,
                                                          const Eigen::MatrixXd& u) const {
  const int nl = num_layers_, nc = mesh_.num_cells();
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(nl, nc);
  for (int i = 0; i < nc; ++i)
    for (int a = 0; a < 3; ++a) {
      const int j = mesh_.cell_edge(i, a);
      const double sl = mesh_.cell_edge_sign(i, a) * mesh_.edge_length_m(j);
      for (int k = 0; k < nl; ++k) d(k, i) += sl * dz_edge(k, j) * u(k, j);
    }
  return d;
}

Eigen::MatrixXd NonHydrostaticCorrection::LayerDivergenceTranspose(const Eigen::MatrixXd& d_bar) const {
  const int nl = num_layers_, nc = mesh_.num_cells();
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(nl, mesh_.num_edges());
  for (int i = 0; i < nc; ++i)
    for (int a = 0; a < 3; ++a) {
      const int j = mesh_.cell_edge(i, a);
      const double sl = mesh_.cell_edge_sign(i, a) * mesh_.edge_length_m(j);
      for (int k = 0; k < nl; ++k) g(k, j) += sl * d_bar(k, i);
    }
  return g;
}

Eigen::MatrixXd NonHydrostaticCorrection::Residual(const Eigen::MatrixXd& d, const Eigen::MatrixXd& wbar) const {
  return ResidualOf(d, wbar, Eigen::VectorXd::Zero(mesh_.num_cells()));
}

void NonHydrostaticCorrection::ResidualTranspose(const Eigen::MatrixXd& c_bar, Eigen::MatrixXd* d_bar,
                                                 Eigen::MatrixXd* wbar_bar) const {
  const int nl = num_layers_, nc = mesh_.num_cells();
  d_bar->resize(nl, nc);
  wbar_bar->resize(nl, nc);
  // D_k and wbar_k enter c_k (from below) and c_k+1 (from above, p < N).
  for (int i = 0; i < nc; ++i)
    for (int k = 0; k < nl; ++k) {
      const double above = k + 1 < nl ? c_bar(k + 1, i) : 0.0;
      (*d_bar)(k, i) = 0.5 * (c_bar(k, i) + above);
      (*wbar_bar)(k, i) = area_[i] * (c_bar(k, i) - above);
    }
}

Eigen::MatrixXd NonHydrostaticCorrection::PressureVelocity(const Eigen::MatrixXd& dz_edge, double dt,
                                                           const Eigen::MatrixXd& q) const {
  const int nl = num_layers_, ne = mesh_.num_edges();
  Eigen::MatrixXd du = Eigen::MatrixXd::Zero(nl, ne);
  for (int j = 0; j < ne; ++j) {
    const bool open = CorrectedBoundary(mesh_, j);
    if (!open && mesh_.is_boundary_edge(j)) continue;
    const int l = mesh_.edge_cells(j)[0], r = open ? -1 : mesh_.edge_cells(j)[1];
    const double c = dt / mesh_.edge_delta_m(j);
    for (int k = 0; k < nl; ++k) {
      if (!(dz_edge(k, j) > 0)) continue;
      const double ql = 0.5 * (q(k, l) + q(k + 1, l));
      du(k, j) = open ? c * ql : -c * (0.5 * (q(k, r) + q(k + 1, r)) - ql);
    }
  }
  return du;
}

Eigen::MatrixXd NonHydrostaticCorrection::PressureVelocityTranspose(const Eigen::MatrixXd& dz_edge, double dt,
                                                                    const Eigen::MatrixXd& du_bar) const {
  const int nl = num_layers_, ne = mesh_.num_edges();
  Eigen::MatrixXd q_bar = Eigen::MatrixXd::Zero(nl + 1, mesh_.num_cells());
  for (int j = 0; j < ne; ++j) {
    const bool open = CorrectedBoundary(mesh_, j);
    if (!open && mesh_.is_boundary_edge(j)) continue;
    const int l = mesh_.edge_cells(j)[0], r = open ? -1 : mesh_.edge_cells(j)[1];
    const double c = dt / mesh_.edge_delta_m(j);
    for (int k = 0; k < nl; ++k) {
      if (!(dz_edge(k, j) > 0)) continue;
      const double half = 0.5 * c * du_bar(k, j);
      q_bar(k, l) += half;
      q_bar(k + 1, l) += half;
      if (open) continue;
      q_bar(k, r) -= half;
      q_bar(k + 1, r) -= half;
    }
  }
  return q_bar;
}

Eigen::MatrixXd NonHydrostaticCorrection::ConstraintResidual(const Input& in, const Eigen::MatrixXd& u,
                                                             const Eigen::MatrixXd& wbar,
                                                             const Eigen::VectorXd& w_top) const {
  return ResidualOf(LayerDivergence(in, u), wbar, w_top);
}

Eigen::MatrixXd NonHydrostaticCorrection::ResidualOf(const Eigen::MatrixXd& d, const Eigen::MatrixXd& wbar,
                                                     const Eigen::VectorXd& w_top) const {
  const int nl = num_layers_, nc = mesh_.num_cells();
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(nl + 1, nc);
  for (int i = 0; i < nc; ++i) {
    for (int p = 0; p <= nl; ++p) {
      const double d_below = p > 0 ? d(p - 1, i) : 0.0, d_above = p < nl ? d(p, i) : 0.0;
      const double w_above = p < nl ? wbar(p, i) : w_top[i], w_below = p > 0 ? wbar(p - 1, i) : 0.0;
      c(p, i) = 0.5 * (d_below + d_above) + area_[i] * (w_above - w_below);
    }
  }
  return c;
}

Eigen::MatrixXd NonHydrostaticCorrection::InterfaceVerticalVelocity(const Input& in, const Eigen::MatrixXd& u) const {
  return VerticalVelocityOf(LayerDivergence(in, u));
}

Eigen::MatrixXd NonHydrostaticCorrection::VerticalVelocityOf(const Eigen::MatrixXd& d) const {
  Eigen::MatrixXd w(num_layers_, mesh_.num_cells());
  for (int i = 0; i < mesh_.num_cells(); ++i) {
    double below = 0.0;
    for (int k = 0; k < num_layers_; ++k) {
      below -= d(k, i) / area_[i];
      w(k, i) = below;
    }
  }
  return w;
}

Eigen::MatrixXd NonHydrostaticCorrection::VerticalVelocityTranspose(const Eigen::MatrixXd& w_bar) const {
  Eigen::MatrixXd d_bar(num_layers_, mesh_.num_cells());
  for (int i = 0; i < mesh_.num_cells(); ++i) {
    double above = 0.0;
    for (int k = num_layers_ - 1; k >= 0; --k) {
      above -= w_bar(k, i) / area_[i];
      d_bar(k, i) = above;
    }
  }
  return d_bar;
}

void NonHydrostaticCorrection::Assemble(const Input& in) {
  const int nl = num_layers_, nc = mesh_.num_cells(), ne = mesh_.num_edges();
  const std::vector<char>& contact = *in.contact;
  double* v = s_.valuePtr();
  std::fill(v, v + s_.nonZeros(), 0.0);
  // An unknown is active unless it is a surface value q_N = 0: of a free
  // cell (an identity row where it is an unknown at all).
  auto active = [&](int p, int i) { return p < nl || contact[i]; };
  // Vertical: per cell and layer, (A / dz) [1 -1; -1 1] on (k, k+1).
  for (int i = 0; i < nc; ++i)
    for (int k = 0; k < nl; ++k) {
      const double c = area_[i] / (*in.dz_cell_m)(k, i);
      const auto& e = cell_entries_[i * nl + k];
      const bool top = active(k + 1, i);
      v[e[0]] += c;
      if (top) {
        v[e[1]] -= c;
        v[e[2]] -= c;
        v[e[3]] += c;
      }
    }
  // Horizontal: per interior edge and wet layer, l dz / (4 delta) s s^T on
  // (k,l), (k+1,l), (k,r), (k+1,r) with s = (1, 1, -1, -1).
  for (int j = 0; j < ne; ++j) {
    if (mesh_.is_boundary_edge(j)) continue;
    const int l = mesh_.edge_cells(j)[0], r = mesh_.edge_cells(j)[1];
    for (int k = 0; k < nl; ++k) {
      const double dz = (*in.dz_edge_m)(k, j);
      if (dz <= 0) continue;
      const double c = mesh_.edge_length_m(j) * dz / (4.0 * mesh_.edge_delta_m(j));
      const bool on[4] = {true, active(k + 1, l), true, active(k + 1, r)};
      const double s[4] = {1.0, 1.0, -1.0, -1.0};
      const auto& e = edge_entries_[static_cast<size_t>(j) * nl + k];
      for (int a = 0; a < 4; ++a) {
        if (!on[a]) continue;
        for (int b = 0; b < 4; ++b)
          if (on[b]) v[e[4 * a + b]] += c * s[a] * s[b];
      }
    }
  }
  // Open boundaries (q = 0 outside): l dz / (4 delta) [1 1; 1 1] on
  // (k,l), (k+1,l).
  for (int j = 0; j < ne; ++j) {
    if (!CorrectedBoundary(mesh_, j)) continue;
    const int l = mesh_.edge_cells(j)[0];
    for (int k = 0; k < nl; ++k) {
      const double dz = (*in.dz_edge_m)(k, j);
      if (dz <= 0) continue;
      const double c = mesh_.edge_length_m(j) * dz / (4.0 * mesh_.edge_delta_m(j));
      const auto& e = cell_entries_[l * nl + k];
      v[e[0]] += c;
      if (active(k + 1, l)) {
        v[e[1]] += c;
        v[e[2]] += c;
        v[e[3]] += c;
      }
    }
  }
  for (int i : hull_cells_)
    if (!contact[i]) v[diagonal_entries_[Unknown(nl, i)]] = 1.0;
}

bool NonHydrostaticCorrection::Prepare(const Input& in, NonHydrostaticSummary* summary) {
  const int nl = num_layers_, nc = mesh_.num_cells();
  const std::vector<char>& contact = *in.contact;
  static const std::vector<int> kNoCells;
  const std::vector<int>& hull_cells = in.hull_cells ? *in.hull_cells : kNoCells;
  if (hull_cells != hull_cells_) BuildPattern(hull_cells);
  summary->contact_cells = 0;
  for (int i = 0; i < nc; ++i) {
    if (contact[i]) ++summary->contact_cells;
    if (contact[i] && top_unknown_[i] < 0) {
      summary->message = fmt::format("nonhydrostatic: cell {} is in contact but not among the hull's cells", i);
      return false;
    }
    for (int k = 0; k < nl; ++k)
      if (!((*in.dz_cell_m)(k, i) > 0)) {
        summary->message = fmt::format(
            "nonhydrostatic: layer {} of cell {} ({:.4g}, {:.4g}) m is dry (the hull reaches below the "
            "top layer's bottom, {:.4g} m); use fewer layers (flow.num_layers = {})",
            k, i, mesh_.cell_centroid(i).x(), mesh_.cell_centroid(i).y(), -options_.depth_m / nl,
            nl);
        return false;
      }
  }
  Assemble(in);
  return true;
}

bool NonHydrostaticCorrection::SolvePressure(const Input& in, const Eigen::MatrixXd& c,
                                             const Eigen::MatrixXd* guess, Eigen::MatrixXd* q_out,
                                             NonHydrostaticSummary* summary) {
  const int nl = num_layers_, nc = mesh_.num_cells();
  const double dt = in.dt_s;
  const std::vector<char>& contact = *in.contact;
  if (!Prepare(in, summary)) return false;
  const int n = static_cast<int>(s_.rows());
  Eigen::VectorXd b(n), x(n);
  for (int i = 0; i < nc; ++i)
    for (int p = 0; p <= nl; ++p) {
      const int u = Unknown(p, i);
      if (u < 0) continue;
      const bool on = p < nl || contact[i];
      b[u] = on ? -c(p, i) / dt : 0.0;
      x[u] = on && guess ? (*guess)(p, i) : 0.0;
    }

  // Conjugate gradients preconditioned by the kept factorization.
  auto factorize = [&]() {
    factor_->ldlt.factorize(s_);
    ++summary->factorizations;
    factor_valid_ = factor_->ldlt.info() == Eigen::Success;
    factor_contact_ = contact;
    return factor_valid_;
  };
  int changes = 0;
  if (factor_valid_)
    for (int i : hull_cells_) changes += contact[i] != factor_contact_[i];
  const bool stale = !factor_valid_ || last_iterations_ > options_.nonhydrostatic_refactor_iterations ||
                     changes > options_.nonhydrostatic_refactor_contact_changes;
  if (stale && !factorize()) {
    summary->message = "nonhydrostatic: the pressure matrix is not positive definite";
    return false;
  }
  const double b_norm = b.norm();
  Eigen::VectorXd r = b - s_ * x;
  int it = 0;
  double r_norm = r.norm();
  if (b_norm > 0 && r_norm > options_.nonhydrostatic_tolerance * b_norm) {
    Eigen::VectorXd z = factor_->ldlt.solve(r), p = z, sp(n);
    double rz = r.dot(z);
    while (it < options_.nonhydrostatic_max_iterations) {
      sp.noalias() = s_ * p;
      const double alpha = rz / p.dot(sp);
      x += alpha * p;
      r -= alpha * sp;
      ++it;
      r_norm = r.norm();
      if (r_norm <= options_.nonhydrostatic_tolerance * b_norm) break;
      z = factor_->ldlt.solve(r);
      const double rz_new = r.dot(z);
      p = z + (rz_new / rz) * p;
      rz = rz_new;
    }
  }
  summary->cg_iterations += it;
  summary->relative_residual = b_norm > 0 ? r_norm / b_norm : 0.0;
  last_iterations_ = it;
  if (b_norm > 0 && r_norm > options_.nonhydrostatic_tolerance * b_norm) {
    summary->message = fmt::format(
        "nonhydrostatic: the pressure solve reached relative residual {:.3g} after {} iterations "
        "(flow.nonhydrostatic_tolerance = {:g}, nonhydrostatic_max_iterations = {})",
        summary->relative_residual, it, options_.nonhydrostatic_tolerance, options_.nonhydrostatic_max_iterations);
    factor_valid_ = false;
    return false;
  }
  q_out->setZero(nl + 1, nc);
  for (int i = 0; i < nc; ++i)
    for (int p = 0; p <= nl; ++p)
      if (Unknown(p, i) >= 0) (*q_out)(p, i) = x[Unknown(p, i)];
  return true;
}

bool NonHydrostaticCorrection::Apply(const Input& in, Eigen::MatrixXd* u, Eigen::MatrixXd* wbar,
                                     Eigen::MatrixXd* q_out, Eigen::VectorXd* eta_change,
                                     NonHydrostaticSummary* summary, Eigen::MatrixXd* w_interface) {
  *summary = NonHydrostaticSummary();
  const int nl = num_layers_, nc = mesh_.num_cells();
  const double dt = in.dt_s;
  const std::vector<char>& contact = *in.contact;
  const Eigen::MatrixXd d0 = LayerDivergence(in, *u);
  Eigen::VectorXd w_top(nc);
  for (int i = 0; i < nc; ++i) w_top[i] = -d0.col(i).sum() / area_[i];
  const Eigen::MatrixXd c0 = ResidualOf(d0, *wbar, w_top);
  if (!SolvePressure(in, c0, &q_guess_, q_out, summary)) return false;
  q_guess_ = *q_out;
  const Eigen::MatrixXd& q = *q_out;
  // The projection.
  const Eigen::MatrixXd du = PressureVelocity(*in.dz_edge_m, dt, q);
  for (int j = 0; j < mesh_.num_edges(); ++j)
    if (CorrectedBoundary(mesh_, j))
      summary->boundary_outflow_m3 +=
          in.theta * dt * mesh_.edge_length_m(j) * in.dz_edge_m->col(j).dot(du.col(j));
  *u += du;
  for (int i = 0; i < nc; ++i)
    for (int k = 0; k < nl; ++k) (*wbar)(k, i) -= dt * (q(k + 1, i) - q(k, i)) / (*in.dz_cell_m)(k, i);
  const Eigen::MatrixXd ddiv = LayerDivergence(in, du);
  eta_change->resize(nc);
  for (int i = 0; i < nc; ++i) (*eta_change)[i] = -in.theta * dt * ddiv.col(i).sum() / area_[i];
  // The divergence is linear in u: the corrected one without another pass.
  const Eigen::MatrixXd d1 = d0 + ddiv;
  const Eigen::MatrixXd c1 = ResidualOf(d1, *wbar, w_top);
  if (w_interface) *w_interface = VerticalVelocityOf(d1);
  for (int i = 0; i < nc; ++i)
    for (int p = 0; p <= nl; ++p)
      if (p < nl || contact[i])
        summary->max_continuity_defect_m_s = std::max(summary->max_continuity_defect_m_s, std::abs(c1(p, i)) / area_[i]);
  return true;
}

}  // namespace rowflow
