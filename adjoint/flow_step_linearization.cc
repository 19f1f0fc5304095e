#include "adjoint/flow_step_linearization.h"

#include "adjoint/nonhydrostatic_linearization.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <cmath>

namespace rowflow::adjoint {

namespace {

// Thomas algorithm for the symmetric tridiagonal system with diagonal `dia`
// and off-diagonal `off` (off[k] couples k and k + 1), rhs in place; the
// same recurrence as the forward step's.
void SolveTridiagonal(int n, const double* off, const double* dia, double* rhs, double* work) {
  work[0] = n > 1 ? off[0] / dia[0] : 0.0;
  rhs[0] /= dia[0];
  for (int k = 1; k < n; ++k) {
    const double m = dia[k] - off[k - 1] * work[k - 1];
    work[k] = k + 1 < n ? off[k] / m : 0.0;
    rhs[k] = (rhs[k] - off[k - 1] * rhs[k - 1]) / m;
  }
  for (int k = n - 2; k >= 0; --k) rhs[k] -= work[k] * rhs[k + 1];
}

// (dA a)_k for a symmetric tridiagonal perturbation (ddia, doff).
double TridiagonalTimes(int n, int k, const double* off, const double* dia, const double* a) {
  double v = dia[k] * a[k];
  if (k > 0) v += off[k - 1] * a[k - 1];
  if (k + 1 < n) v += off[k] * a[k + 1];
  return v;
}

}  // namespace

bool FlowLinearizationOptions::IsValid(std::string* error) const {
  if (!(degenerate_tolerance_m >= 0)) {
    *error = fmt::format("degenerate_tolerance_m = {} must be >= 0", degenerate_tolerance_m);
    return false;
  }
  return true;
}

struct FlowStepLinearization::Impl {
  Impl(const HydrostaticStep& s, const FlowLinearizationOptions& opt)
      : step(s), mesh(s.mesh()), o(s.options()), options(opt) {
    viscosity_transpose = step.viscosity_laplacian().transpose();
  }

  const HydrostaticStep& step;
  const Mesh& mesh;
  const FlowOptions& o;
  FlowLinearizationOptions options;
  Eigen::SparseMatrix<double> viscosity_transpose;

  // The linearization point.
  double dt = 0.0;
  const FlowState* before = nullptr;
  const HullSamples* hull = nullptr;
  FrameMotion frame;
  const FlowStepTrace* trace = nullptr;
  // Per pass: the Newton matrix K and its factor; contact status per sample
  // (1: pressed, Psi_q <= H_i); the edge couplings c_j of T.
  struct PassData {
    std::unique_ptr<DualGraphMatrix> k;
    std::unique_ptr<SpdFactorization> factor;
    // The forward solver's kept factor when it is of exactly this K
    // (ConstrainedElevationSolver::KeptFactorOf), with its factorization
    // count then; own_current: `factor` holds K's own factorization.
    const SpdFactorization* borrowed = nullptr;
    int borrowed_count = 0;
    bool own_current = false;
    std::vector<char> pressed;
    Eigen::VectorXd coupling;
  };
  std::vector<PassData> passes;
  // The coupled body: C, E (A_i/Q-weighted sums over pressed samples), K^-1 C,
  // K^-1 E^T and the Schur complement's factor (last pass).
  const CoupledBodyBlock* body = nullptr;
  Eigen::MatrixXd c_cols, e_rows, y_cols;
  // K^-1 E^T, for the adjoint only: formed on its first use after Linearize.
  Eigen::MatrixXd z_cols;
  bool z_ready = false;
  Eigen::PartialPivLU<Eigen::MatrixXd> schur;
  int m_body() const { return body ? body->num_dofs : 0; }
  // Per layer: the primal nodal vectors of u^n (semi-Lagrangian).
  std::vector<std::vector<Eigen::Vector2d>> nodal;
  // The correction step (flow.pressure = "nonhydrostatic"), else null.
  std::unique_ptr<NonHydrostaticLinearization> nonhydrostatic;

  int nl() const { return o.num_layers; }
  // A factor of pass p's K: the borrowed one while the forward solver has
  // not refactorized since, else K's own (factorized on first need).
  const SpdFactorization& FactorOf(int p) {
    PassData& pd = passes[p];
    if (pd.borrowed && pd.borrowed->num_factorizations() == pd.borrowed_count) return *pd.borrowed;
    pd.borrowed = nullptr;
    if (!pd.own_current) {
      pd.factor->Factorize(*pd.k);
      pd.own_current = true;
    }
    return *pd.factor;
  }
  // Undisturbed water relative to the frame at t^{n+1}, and the frame's
  // acceleration over the step (the frame force is minus it).
  Eigen::Vector2d ExteriorVelocity() const { return -frame.velocity_new_m_s; }
  Eigen::Vector2d FrameAcceleration() const {
    return (frame.velocity_new_m_s - frame.velocity_old_m_s) / dt;
  }
  double FlatherC() const { return std::sqrt(o.gravity_m_s2 / o.depth_m); }
  HydrostaticStep::OpenRegime Regime(int j) const {
    return static_cast<HydrostaticStep::OpenRegime>(trace->boundary_regime[j]);
  }
  // The layer whose thickness follows the edge surface (the top wet layer
  // when the surface lies inside it), or -1.
  int SensitiveLayer(const FlowStepTrace::Pass& p, int j) const {
    return step.SurfaceLayer(p.dz_m.col(j).data(), step.EdgeSurface(p.eta_depth_m, j));
  }
  // The primal tridiagonal matrix of interior edge j in pass p.
  void Tridiagonal(const FlowStepTrace::Pass& p, int j, double* dia, double* off) const {
    const int n = nl();
    const double* dz = p.dz_m.col(j).data();
    const double sponge = step.sponge_rate_per_s()[j];
    int top = -1;
    for (int k = 0; k < n; ++k) {
      off[k] = 0.0;
      if (dz[k] > 0) top = k;
      dia[k] = dz[k] > 0 ? dz[k] * (1.0 + dt * sponge) : 1.0;
    }
    dia[0] += dt * trace->friction_gamma_m_s[j];
    if (o.vertical_viscosity_m2_s > 0)
      for (int k = 0; k < top; ++k) {
        const double c = dt * o.vertical_viscosity_m2_s / (0.5 * (dz[k] + dz[k + 1]));
        dia[k] += c;
        dia[k + 1] += c;
        off[k] = -c;
      }
  }
  // The P1 interpolant's gradient of nodal field nv in `cell`, times dx;
  // and its transpose times v.
  Eigen::Vector2d GradientTimes(const std::vector<Eigen::Vector2d>& nv, int cell,
                                const Eigen::Vector2d& dx) const {
    const auto& t = mesh.cell_nodes(cell);
    const Eigen::Matrix2d& gb = step.locator().BarycentricGradient(cell);
    return (nv[t[1]] - nv[t[0]]) * gb.row(0).dot(dx) + (nv[t[2]] - nv[t[0]]) * gb.row(1).dot(dx);
  }
  Eigen::Vector2d GradientTransposeTimes(const std::vector<Eigen::Vector2d>& nv, int cell,
                                         const Eigen::Vector2d& v) const {
    const auto& t = mesh.cell_nodes(cell);
    const Eigen::Matrix2d& gb = step.locator().BarycentricGradient(cell);
    return gb.row(0).transpose() * (nv[t[1]] - nv[t[0]]).dot(v) +
           gb.row(1).transpose() * (nv[t[2]] - nv[t[0]]).dot(v);
  }
  Eigen::Vector2d VelocityGradientTimes(int k, int cell, const Eigen::Vector2d& dx) const {
    return GradientTimes(nodal[k], cell, dx);
  }
  Eigen::Vector2d VelocityGradientTransposeTimes(int k, int cell, const Eigen::Vector2d& v) const {
    return GradientTransposeTimes(nodal[k], cell, v);
  }

  void SemiLagrangianTangent(const Eigen::MatrixXd& du, const Eigen::Vector2d& du_ext,
                             Eigen::MatrixXd* dfu) const;
  void SemiLagrangianAdjoint(const Eigen::MatrixXd& fu_bar, Eigen::MatrixXd* u_bar,
                             Eigen::Vector2d* u_ext_bar) const;
  // MacCormack's round trip (flow/semi_lagrangian.h), about the trace's
  // forward paths. Tangent: dfu holds du^ on entry, the corrected tangent on
  // return. Adjoint: from fu_bar, hat_bar (for u^) is set and u_bar added to.
  bool maccormack() const { return o.semi_lagrangian == "maccormack"; }
  void MacCormackTangent(const Eigen::MatrixXd& du, Eigen::MatrixXd* dfu) const;
  void MacCormackAdjoint(const Eigen::MatrixXd& fu_bar, Eigen::MatrixXd* hat_bar,
                         Eigen::MatrixXd* u_bar) const;
  // Per layer: u^'s nodal vectors (maccormack only).
  std::vector<std::vector<Eigen::Vector2d>> hat_nodal;
};

void FlowStepLinearization::Impl::MacCormackTangent(const Eigen::MatrixXd& du,
                                                    Eigen::MatrixXd* dfu) const {
  const int ne = mesh.num_edges();
  const CharacteristicTrace& ct = trace->characteristics;
  const VelocityReconstruction& rec = step.reconstruction();
  std::vector<Eigen::Vector2d> cells, du_nodal, dhat_nodal;
  for (int k = 0; k < nl(); ++k) {
    const Eigen::VectorXd duk = du.row(k).transpose(), dhat = dfu->row(k).transpose();
    rec.CellVectors(duk, &cells);
    rec.NodalVectors(cells, &du_nodal);
    rec.CellVectors(dhat, &cells);
    rec.NodalVectors(cells, &dhat_nodal);
    for (int j = 0; j < ne; ++j) {
      const int path = k * ne + j, first = ct.forward_offset[path], last = ct.forward_offset[path + 1] - 1;
      if (last < first) continue;
      const double h = ct.forward_substep_s[path];
      Eigen::Vector2d dx = Eigen::Vector2d::Zero();
      for (int s = first; s < last; ++s) {
        const int cell = ct.forward_cell[s];
        const Eigen::Vector3d b = step.locator().Barycentric(cell, ct.forward_point_m[s]);
        dx += h * (rec.Interpolate(du_nodal, cell, b) + GradientTimes(nodal[k], cell, dx));
      }
      const int cell = ct.forward_cell[last];
      const Eigen::Vector3d b = step.locator().Barycentric(cell, ct.forward_point_m[last]);
      const double dtilde =
          (rec.Interpolate(dhat_nodal, cell, b) + GradientTimes(hat_nodal[k], cell, dx)).dot(mesh.edge_normal(j));
      (*dfu)(k, j) = dhat[j] + 0.5 * (duk[j] - dtilde);
    }
  }
}

void FlowStepLinearization::Impl::MacCormackAdjoint(const Eigen::MatrixXd& fu_bar,
                                                    Eigen::MatrixXd* hat_bar,
                                                    Eigen::MatrixXd* u_bar) const {
  const int ne = mesh.num_edges(), nc = mesh.num_cells(), nn = mesh.num_nodes();
  const CharacteristicTrace& ct = trace->characteristics;
  const VelocityReconstruction& rec = step.reconstruction();
  *hat_bar = fu_bar;
  std::vector<Eigen::Vector2d> u_nodal_bar, hat_nodal_bar, cell_bar;
  Eigen::VectorXd row_bar(ne);
  for (int k = 0; k < nl(); ++k) {
    u_nodal_bar.assign(nn, Eigen::Vector2d::Zero());
    hat_nodal_bar.assign(nn, Eigen::Vector2d::Zero());
    for (int j = 0; j < ne; ++j) {
      const int path = k * ne + j, first = ct.forward_offset[path], last = ct.forward_offset[path + 1] - 1;
      const double f = fu_bar(k, j);
      if (last < first || f == 0.0) continue;
      (*u_bar)(k, j) += 0.5 * f;
      const Eigen::Vector2d tilde_bar = -0.5 * f * mesh.edge_normal(j);
      int cell = ct.forward_cell[last];
      Eigen::Vector3d b = step.locator().Barycentric(cell, ct.forward_point_m[last]);
      const auto& tl = mesh.cell_nodes(cell);
      for (int a = 0; a < 3; ++a) hat_nodal_bar[tl[a]] += b[a] * tilde_bar;
      Eigen::Vector2d x_bar = GradientTransposeTimes(hat_nodal[k], cell, tilde_bar);
      const double h = ct.forward_substep_s[path];
      for (int s = last - 1; s >= first; --s) {
        cell = ct.forward_cell[s];
        b = step.locator().Barycentric(cell, ct.forward_point_m[s]);
        const Eigen::Vector2d v_bar = h * x_bar;
        const auto& t = mesh.cell_nodes(cell);
        for (int a = 0; a < 3; ++a) u_nodal_bar[t[a]] += b[a] * v_bar;
        x_bar += GradientTransposeTimes(nodal[k], cell, v_bar);
      }
    }
    for (auto [nodal_bar, out] : {std::pair{&hat_nodal_bar, hat_bar}, std::pair{&u_nodal_bar, u_bar}}) {
      cell_bar.assign(nc, Eigen::Vector2d::Zero());
      rec.AddNodalVectorsTranspose(*nodal_bar, &cell_bar);
      row_bar.setZero();
      rec.AddCellVectorsTranspose(cell_bar, row_bar);
      out->row(k) += row_bar.transpose();
    }
  }
}

void FlowStepLinearization::Impl::SemiLagrangianTangent(const Eigen::MatrixXd& du,
                                                        const Eigen::Vector2d& du_ext,
                                                        Eigen::MatrixXd* dfu) const {
  const int ne = mesh.num_edges();
  const CharacteristicTrace& ct = trace->characteristics;
  const VelocityReconstruction& rec = step.reconstruction();
  dfu->setZero(nl(), ne);
  std::vector<Eigen::Vector2d> dcell, dnodal;
  for (int k = 0; k < nl(); ++k) {
    const Eigen::VectorXd duk = du.row(k).transpose();
    rec.CellVectors(duk, &dcell);
    rec.NodalVectors(dcell, &dnodal);
    for (int j = 0; j < ne; ++j) {
      const int path = k * ne + j;
      if (ct.end[path] == CharacteristicTrace::kZero) continue;
      if (ct.end[path] == CharacteristicTrace::kExterior) {
        (*dfu)(k, j) = du_ext.dot(mesh.edge_normal(j));
        continue;
      }
      const double h = ct.substep_s[path];
      Eigen::Vector2d dx = Eigen::Vector2d::Zero(), dv = Eigen::Vector2d::Zero();
      for (int s = ct.offset[path]; s < ct.offset[path + 1]; ++s) {
        const int cell = ct.cell[s];
        const Eigen::Vector3d b = step.locator().Barycentric(cell, ct.point_m[s]);
        dv = rec.Interpolate(dnodal, cell, b) + VelocityGradientTimes(k, cell, dx);
        dx -= h * dv;
      }
      (*dfu)(k, j) = dv.dot(mesh.edge_normal(j));
    }
  }
}

void FlowStepLinearization::Impl::SemiLagrangianAdjoint(const Eigen::MatrixXd& fu_bar,
                                                        Eigen::MatrixXd* u_bar,
                                                        Eigen::Vector2d* u_ext_bar) const {
  const int ne = mesh.num_edges(), nc = mesh.num_cells(), nn = mesh.num_nodes();
  const CharacteristicTrace& ct = trace->characteristics;
  const VelocityReconstruction& rec = step.reconstruction();
  std::vector<Eigen::Vector2d> nodal_bar, cell_bar;
  Eigen::VectorXd uk_bar(ne);
  for (int k = 0; k < nl(); ++k) {
    nodal_bar.assign(nn, Eigen::Vector2d::Zero());
    for (int j = 0; j < ne; ++j) {
      const int path = k * ne + j;
      const double f = fu_bar(k, j);
      if (f == 0.0 || ct.end[path] == CharacteristicTrace::kZero) continue;
      if (ct.end[path] == CharacteristicTrace::kExterior) {
        *u_ext_bar += f * mesh.edge_normal(j);
        continue;
      }
      const double h = ct.substep_s[path];
      Eigen::Vector2d v_bar = f * mesh.edge_normal(j), x_bar = Eigen::Vector2d::Zero();
      for (int s = ct.offset[path + 1] - 1; s >= ct.offset[path]; --s) {
        const int cell = ct.cell[s];
        const Eigen::Vector3d b = step.locator().Barycentric(cell, ct.point_m[s]);
        const auto& t = mesh.cell_nodes(cell);
        for (int a = 0; a < 3; ++a) nodal_bar[t[a]] += b[a] * v_bar;
        x_bar += VelocityGradientTransposeTimes(k, cell, v_bar);
        v_bar = -h * x_bar;
      }
    }
    cell_bar.assign(nc, Eigen::Vector2d::Zero());
    rec.AddNodalVectorsTranspose(nodal_bar, &cell_bar);
    uk_bar.setZero();
    rec.AddCellVectorsTranspose(cell_bar, uk_bar);
    u_bar->row(k) += uk_bar.transpose();
  }
}

FlowStepLinearization::FlowStepLinearization(const HydrostaticStep& step,
                                             const FlowLinearizationOptions& options)
    : impl_(nullptr) {
  if (step.options().semi_lagrangian == "exact_at_rest")
    throw std::invalid_argument(
        "the flow step's linearization does not differentiate flow.semi_lagrangian = "
        "\"exact_at_rest\" (experimental); use \"smoothing\" or \"maccormack\"");
  impl_ = std::make_unique<Impl>(step, options);
  if (step.options().nonhydrostatic())
    impl_->nonhydrostatic = std::make_unique<NonHydrostaticLinearization>(step);
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument(error);
}

FlowStepLinearization::~FlowStepLinearization() = default;

FlowLinearizationSummary FlowStepLinearization::Linearize(double dt, const FlowState& before,
                                                          const HullSamples* hull,
                                                          const FrameMotion& frame,
                                                          const FlowStepTrace& trace,
                                                          const CoupledBodyBlock* body) {
  Impl& m = *impl_;
  FlowLinearizationSummary summary;
  const Mesh& mesh = m.mesh;
  const FlowOptions& o = m.o;
  const int ne = mesh.num_edges(), nc = mesh.num_cells(), nl = o.num_layers;
  if (trace.passes.empty() || trace.fu_m_s.cols() != ne ||
      static_cast<int>(trace.boundary_regime.size()) != ne) {
    summary.message = "the trace is empty or from another mesh (HydrostaticStep::Advance fills it)";
    return summary;
  }
  if (body && (trace.passes.size() != 1 || !hull || hull->empty())) {
    summary.message = "a coupled body needs one pass of the elevation solve and a hull";
    return summary;
  }
  m.body = body;
  m.dt = dt;
  m.before = &before;
  m.hull = hull && !hull->empty() ? hull : nullptr;
  m.frame = frame;
  m.trace = &trace;
  const double g = o.gravity_m_s2, theta = o.theta;
  // Primal nodal vectors of u^n per layer.
  m.nodal.resize(nl);
  std::vector<Eigen::Vector2d> cell;
  for (int k = 0; k < nl; ++k) {
    const Eigen::VectorXd uk = before.u_m_s.row(k).transpose();
    m.step.reconstruction().CellVectors(uk, &cell);
    m.step.reconstruction().NodalVectors(cell, &m.nodal[k]);
  }
  if (m.maccormack()) {
    const CharacteristicTrace& ct = trace.characteristics;
    if (ct.hat_m_s.rows() != nl || ct.forward_offset.size() != ct.offset.size()) {
      summary.message = "the trace has no MacCormack round trip (HydrostaticStep::Advance fills it)";
      return summary;
    }
    m.hat_nodal.resize(nl);
    for (int k = 0; k < nl; ++k) {
      const Eigen::VectorXd hk = ct.hat_m_s.row(k).transpose();
      m.step.reconstruction().CellVectors(hk, &cell);
      m.step.reconstruction().NodalVectors(cell, &m.hat_nodal[k]);
    }
  }
  const int np = static_cast<int>(trace.passes.size());
  if (static_cast<int>(m.passes.size()) < np) m.passes.resize(np);
  const Eigen::VectorXd& area = m.step.cell_area_m2();
  const double c_fl = m.FlatherC();
  for (int p = 0; p < np; ++p) {
    const FlowStepTrace::Pass& tp = trace.passes[p];
    Impl::PassData& pd = m.passes[p];
    if (!pd.k) {
      pd.k = std::make_unique<DualGraphMatrix>(mesh);
      pd.factor = std::make_unique<SpdFactorization>(*pd.k);
    }
    // K = T + diag(A_i n_free / Q): T as the forward pass assembled it.
    DualGraphMatrix& k = *pd.k;
    k.SetZero();
    pd.coupling = Eigen::VectorXd::Zero(ne);
    for (int j = 0; j < ne; ++j) {
      const double len = mesh.edge_length_m(j);
      if (mesh.is_boundary_edge(j)) {
        if (m.Regime(j) == HydrostaticStep::OpenRegime::kFlather)
          k.AddDiagonal(mesh.edge_cells(j)[0],
                        theta * dt * len * tp.dz_m.col(j).sum() * c_fl);
        continue;
      }
      const double q = tp.dz_m.col(j).dot(tp.ainv_dz.col(j));
      pd.coupling[j] = g * theta * theta * dt * dt * len / mesh.edge_delta_m(j) * q;
      k.AddEdgeCoupling(j, pd.coupling[j]);
    }
    for (int i = 0; i < nc; ++i) {
      const double s = m.step.sponge_cell_rate_per_s()[i];
      if (s > 0 && m.step.elevation_sponge()) k.AddDiagonal(i, dt * s * area[i]);
    }
    std::vector<double> diag(area.data(), area.data() + nc);
    pd.pressed.clear();
    if (m.hull) {
      const int qn = m.hull->samples_per_cell;
      pd.pressed.resize(m.hull->psi_m.size());
      for (size_t s = 0; s < m.hull->cells.size(); ++s) {
        const int i = m.hull->cells[s];
        int free = 0;
        for (int a = 0; a < qn; ++a) {
          const double psi = m.hull->psi_m[s * qn + a];
          const bool is_free = psi > tp.head_m[i];
          pd.pressed[s * qn + a] = !is_free;
          free += is_free;
          if (std::abs(psi - tp.head_m[i]) <= m.options.degenerate_tolerance_m)
            ++summary.degenerate_samples;
        }
        diag[i] = area[i] * free / qn;
      }
    }
    for (int i = 0; i < nc; ++i) k.AddDiagonal(i, diag[i]);
    // The last pass's K is the forward solver's last Newton matrix: its kept
    // factor serves when it is of exactly that matrix.
    pd.borrowed = p + 1 == np ? m.step.contact_solver().KeptFactorOf(k) : nullptr;
    pd.own_current = false;
    if (pd.borrowed) {
      pd.borrowed_count = pd.borrowed->num_factorizations();
      ++summary.borrowed_factors;
      continue;
    }
    ++summary.factorizations;
    if (!pd.factor->Factorize(k)) {
      summary.message = fmt::format("pass {}: the Newton matrix is not positive definite", p);
      return summary;
    }
    pd.own_current = true;
  }
  if (body) {
    // The body's block about the converged (H, q^{n+1}) of the one pass.
    const int mb = body->num_dofs, qn = hull->samples_per_cell;
    const Impl::PassData& pd = m.passes[0];
    const Eigen::VectorXd& head = trace.passes[0].head_m;
    const double ps = body->pressure_scale;
    m.c_cols.setZero(nc, mb);
    m.e_rows.setZero(mb, nc);
    Eigen::MatrixXd d = body->residual_jacobian;
    for (size_t slot = 0; slot < hull->cells.size(); ++slot) {
      const int i = hull->cells[slot];
      const double w = area[i] / qn;
      for (int a = 0; a < qn; ++a) {
        const size_t q = slot * qn + a;
        if (!pd.pressed[q]) continue;
        const double depth = head[i] - hull->psi_m[q];
        m.c_cols.row(i) += w * body->psi_sensitivity.row(q);
        m.e_rows.col(i) -= ps * w * body->force_arm.row(q).transpose();
        d += ps * w * body->force_arm.row(q).transpose() * body->psi_sensitivity.row(q);
        for (int r = 0; r < mb; ++r)
          for (int c = 0; c < mb; ++c) d(r, c) -= ps * w * depth * body->force_arm_derivative(q, r * mb + c);
      }
    }
    m.y_cols.resize(nc, mb);
    Eigen::VectorXd col;
    for (int a = 0; a < mb; ++a) {
      m.FactorOf(0).Solve(m.c_cols.col(a), &col);
      m.y_cols.col(a) = col;
    }
    m.z_ready = false;
    m.schur.compute(d - m.e_rows * m.y_cols);
  }
  if (m.nonhydrostatic && !m.nonhydrostatic->Linearize(dt, before, trace, &summary.message)) return summary;
  summary.ok = true;
  return summary;
}

FlowStepInputs FlowStepLinearization::ZeroInputs() const {
  const Impl& m = *impl_;
  FlowStepInputs z;
  z.u_m_s = Eigen::MatrixXd::Zero(m.nl(), m.mesh.num_edges());
  z.head_m = Eigen::VectorXd::Zero(m.mesh.num_cells());
  z.eta_m = Eigen::VectorXd::Zero(m.mesh.num_cells());
  z.psi_m = Eigen::VectorXd::Zero(m.hull ? m.hull->psi_m.size() : 0);
  if (m.nonhydrostatic) z.w_m_s = Eigen::MatrixXd::Zero(m.nl(), m.mesh.num_cells());
  z.body_rhs = Eigen::VectorXd::Zero(m.m_body());
  return z;
}

FlowStepOutputs FlowStepLinearization::ZeroOutputs() const {
  const Impl& m = *impl_;
  FlowStepOutputs z;
  z.u_m_s = Eigen::MatrixXd::Zero(m.nl(), m.mesh.num_edges());
  z.head_m = Eigen::VectorXd::Zero(m.mesh.num_cells());
  z.eta_m = Eigen::VectorXd::Zero(m.mesh.num_cells());
  if (m.nonhydrostatic) z.w_m_s = Eigen::MatrixXd::Zero(m.nl(), m.mesh.num_cells());
  z.body_dofs = Eigen::VectorXd::Zero(m.m_body());
  return z;
}

void FlowStepLinearization::Tangent(const FlowStepInputs& d, FlowStepOutputs* out) const {
  const Impl& m = *impl_;
  const Mesh& mesh = m.mesh;
  const FlowOptions& o = m.o;
  const FlowStepTrace& tr = *m.trace;
  const FlowState& before = *m.before;
  const int ne = mesh.num_edges(), nc = mesh.num_cells(), nl = o.num_layers;
  const double dt = m.dt, g = o.gravity_m_s2, theta = o.theta, c_fl = m.FlatherC();
  const Eigen::VectorXd& area = m.step.cell_area_m2();
  const Eigen::Vector2d u_ext = m.ExteriorVelocity(), a_f = m.FrameAcceleration();
  const Eigen::Vector2d du_ext = -d.frame_velocity_new_m_s;
  const Eigen::Vector2d da_f = (d.frame_velocity_new_m_s - d.frame_velocity_old_m_s) / dt;

  // 1-2. Semi-Lagrangian term and horizontal viscosity.
  Eigen::MatrixXd dfu;
  m.SemiLagrangianTangent(d.u_m_s, -d.frame_velocity_old_m_s, &dfu);
  if (m.maccormack()) m.MacCormackTangent(d.u_m_s, &dfu);
  if (o.horizontal_viscosity_m2_s > 0) {
    const int sub = m.step.ViscositySubsteps(dt);
    const double c = dt / sub * o.horizontal_viscosity_m2_s;
    Eigen::VectorXd uk(ne);
    for (int k = 0; k < nl; ++k) {
      uk = d.u_m_s.row(k).transpose();
      for (int s = 0; s < sub; ++s) uk += c * (m.step.viscosity_laplacian() * uk);
      for (int j = 0; j < ne; ++j)
        if (!mesh.is_boundary_edge(j)) dfu(k, j) += uk[j] - d.u_m_s(k, j);
    }
  }
  // Chezy coefficient gamma = g |u_b|_r / C^2, |u_b|_r = sqrt(|u_b|^2 + u_r^2).
  Eigen::VectorXd dgamma = Eigen::VectorXd::Zero(ne);
  if (o.chezy_m05_s > 0) {
    std::vector<Eigen::Vector2d> dcell;
    const Eigen::VectorXd du0 = d.u_m_s.row(0).transpose();
    m.step.reconstruction().CellVectors(du0, &dcell);
    const double c2 = o.chezy_m05_s * o.chezy_m05_s;
    for (int j = 0; j < ne; ++j) {
      if (mesh.is_boundary_edge(j)) continue;
      const Eigen::Vector2d& ub = tr.bottom_velocity_m_s[j];
      const double nrm = std::hypot(ub.norm(), o.chezy_regularization_m_s);
      const auto [l, r] = mesh.edge_cells(j);
      const Eigen::Vector2d dub = 0.5 * (dcell[l] + dcell[r]) + d.frame_velocity_old_m_s;
      if (nrm > 0) dgamma[j] = g * ub.dot(dub) / (nrm * c2);
      dgamma[j] -= 2 * tr.friction_gamma_m_s[j] * d.chezy_m05_s / o.chezy_m05_s;
    }
  }

  // 3-4. The passes of the elevation solve.
  const int np = static_cast<int>(tr.passes.size());
  std::vector<double> dia(nl), off(nl), work(nl), ddia(nl), doff(nl), ddz(nl), t1(nl), t2(nl);
  Eigen::VectorXd deta_prev, dh, deta_new, deta_depth, db(nc), dth(nc), dq;
  Eigen::MatrixXd da1(nl, ne), da2(nl, ne);
  for (int p = 0; p < np; ++p) {
    const FlowStepTrace::Pass& tp = tr.passes[p];
    const Impl::PassData& pd = m.passes[p];
    deta_depth = p == 0 ? d.eta_m : Eigen::VectorXd(0.5 * (d.eta_m + deta_prev));
    db = area.cwiseProduct(d.eta_m);
    dth.setZero();
    da1.setZero();
    da2.setZero();
    for (int j = 0; j < ne; ++j) {
      const bool boundary = mesh.is_boundary_edge(j);
      if (boundary && m.Regime(j) == HydrostaticStep::OpenRegime::kWall) continue;
      const double* dz = tp.dz_m.col(j).data();
      const int sens = m.SensitiveLayer(tp, j);
      const double deta_e = m.step.EdgeSurface(deta_depth, j);
      double depth = 0, ddepth = sens >= 0 ? deta_e : 0.0, flux_old = 0, dflux_old = 0;
      // Continuity's explicit velocity (FlowOptions::explicit_flux_velocity).
      const bool advected = !boundary && o.AdvectedExplicitFlux();
      const Eigen::MatrixXd& u_old = advected ? tr.fu_m_s : before.u_m_s;
      const Eigen::MatrixXd& du_old = advected ? dfu : d.u_m_s;
      for (int k = 0; k < nl; ++k) {
        ddz[k] = k == sens ? deta_e : 0.0;
        depth += dz[k];
        flux_old += dz[k] * u_old(k, j);
        dflux_old += ddz[k] * u_old(k, j) + dz[k] * du_old(k, j);
      }
      (void)flux_old;
      const double len = mesh.edge_length_m(j);
      const Eigen::Vector2d& n = mesh.edge_normal(j);
      const int l = mesh.edge_cells(j)[0];
      if (boundary) {
        if (m.Regime(j) == HydrostaticStep::OpenRegime::kFlather) {
          const double un_ext = u_ext.dot(n), dun_ext = du_ext.dot(n);
          dth[l] += theta * dt * len * ddepth * c_fl * tp.head_m[l];
          db[l] -= theta * dt * len * (ddepth * un_ext + depth * dun_ext) +
                   (1 - theta) * dt * len * dflux_old;
        } else {
          const double un = tr.fu_m_s.col(j).mean() - dt * a_f.dot(n);
          const double dun = dfu.col(j).mean() - dt * da_f.dot(n);
          const double dflux_new = ddepth * un + depth * dun;
          db[l] -= dt * len * (theta * dflux_new + (1 - theta) * dflux_old);
        }
        continue;
      }
      const int r = mesh.edge_cells(j)[1];
      const double delta = mesh.edge_delta_m(j), sponge = m.step.sponge_rate_per_s()[j];
      const double gamma = tr.friction_gamma_m_s[j];
      const double grad_old = g * (1 - theta) * dt / delta * (before.head_m[r] - before.head_m[l]);
      const double dgrad_old = g * (1 - theta) * dt / delta * (d.head_m[r] - d.head_m[l]);
      const double un_ext = u_ext.dot(n), dun_ext = du_ext.dot(n);
      const double acc = a_f.dot(n), dacc = da_f.dot(n);
      m.Tridiagonal(tp, j, dia.data(), off.data());
      int top = -1;
      for (int k = 0; k < nl; ++k) {
        doff[k] = 0.0;
        if (dz[k] > 0) top = k;
        ddia[k] = dz[k] > 0 ? ddz[k] * (1.0 + dt * sponge) : 0.0;
      }
      ddia[0] += dt * dgamma[j];
      if (o.vertical_viscosity_m2_s > 0)
        for (int k = 0; k < top; ++k) {
          const double c = dt * o.vertical_viscosity_m2_s / (0.5 * (dz[k] + dz[k + 1]));
          const double dc = -c * (ddz[k] + ddz[k + 1]) / (dz[k] + dz[k + 1]);
          ddia[k] += dc;
          ddia[k + 1] += dc;
          doff[k] = -dc;
        }
      const double* a1 = tp.ainv_dz.col(j).data();
      const double* a2 = tp.ainv_g_m_s.col(j).data();
      for (int k = 0; k < nl; ++k) {
        double drhs1 = 0, drhs2 = 0;
        if (dz[k] > 0) {
          const double x = tr.fu_m_s(k, j) - dt * acc + dt * sponge * un_ext - grad_old;
          const double dx = dfu(k, j) - dt * dacc + dt * sponge * dun_ext - dgrad_old;
          drhs1 = ddz[k];
          drhs2 = ddz[k] * x + dz[k] * dx;
        }
        if (k == 0) drhs2 += dt * (dgamma[j] * un_ext + gamma * dun_ext);
        t1[k] = drhs1 - TridiagonalTimes(nl, k, doff.data(), ddia.data(), a1);
        t2[k] = drhs2 - TridiagonalTimes(nl, k, doff.data(), ddia.data(), a2);
      }
      SolveTridiagonal(nl, off.data(), dia.data(), t1.data(), work.data());
      SolveTridiagonal(nl, off.data(), dia.data(), t2.data(), work.data());
      double dq = 0, drf = 0;
      for (int k = 0; k < nl; ++k) {
        da1(k, j) = t1[k];
        da2(k, j) = t2[k];
        dq += ddz[k] * a1[k] + dz[k] * t1[k];
        drf += ddz[k] * a2[k] + dz[k] * t2[k];
      }
      const double dc = g * theta * theta * dt * dt * len / delta * dq;
      dth[l] += dc * (tp.head_m[l] - tp.head_m[r]);
      dth[r] += dc * (tp.head_m[r] - tp.head_m[l]);
      const double dflux = dt * len * (theta * drf + (1 - theta) * dflux_old);
      db[l] -= dflux;
      db[r] += dflux;
    }
    // K dH = db - dT H - dW/dPsi dPsi.
    Eigen::VectorXd rhs = db - dth;
    const int qn = m.hull ? m.hull->samples_per_cell : 1;
    if (m.hull)
      for (size_t s = 0; s < m.hull->cells.size(); ++s) {
        const int i = m.hull->cells[s];
        for (int a = 0; a < qn; ++a)
          if (pd.pressed[s * qn + a]) rhs[i] -= area[i] / qn * d.psi_m[s * qn + a];
      }
    impl_->FactorOf(p).Solve(rhs, &dh);
    // The samples' perturbation: given, plus the body's motion.
    Eigen::VectorXd dpsi = d.psi_m;
    if (m.body) {
      const CoupledBodyBlock& b = *m.body;
      Eigen::VectorXd r_b = d.body_rhs;
      for (size_t s = 0; s < m.hull->cells.size(); ++s) {
        const int i = m.hull->cells[s];
        for (int a = 0; a < qn; ++a)
          if (pd.pressed[s * qn + a])
            r_b -= b.pressure_scale * area[i] / qn * d.psi_m[s * qn + a] *
                   b.force_arm.row(s * qn + a).transpose();
      }
      dq = m.schur.solve(r_b - m.e_rows * dh);
      dh -= m.y_cols * dq;
      dpsi += b.psi_sensitivity * dq;
    }
    deta_new = dh;
    if (m.hull)
      for (size_t s = 0; s < m.hull->cells.size(); ++s) {
        const int i = m.hull->cells[s];
        double v = 0;
        for (int a = 0; a < qn; ++a)
          v += pd.pressed[s * qn + a] ? dpsi[s * qn + a] : dh[i];
        deta_new[i] = v / qn;
      }
    deta_prev = deta_new;
  }

  // 5. Back-substitution with the last pass.
  const FlowStepTrace::Pass& last = tr.passes.back();
  out->u_m_s.setZero(nl, ne);
  for (int j = 0; j < ne; ++j) {
    const int l = mesh.edge_cells(j)[0];
    const Eigen::Vector2d& n = mesh.edge_normal(j);
    if (mesh.is_boundary_edge(j)) {
      double dun = 0;
      switch (m.Regime(j)) {
        case HydrostaticStep::OpenRegime::kWall: continue;
        case HydrostaticStep::OpenRegime::kFlather: dun = du_ext.dot(n) + c_fl * dh[l]; break;
        case HydrostaticStep::OpenRegime::kSupercriticalOutflow:
          dun = dfu.col(j).mean() - dt * da_f.dot(n);
          break;
      }
      for (int k = 0; k < nl; ++k) out->u_m_s(k, j) = last.dz_m(k, j) > 0 ? dun : 0.0;
      continue;
    }
    const int r = mesh.edge_cells(j)[1];
    const double s = g * theta * dt / mesh.edge_delta_m(j);
    const double grad = s * (last.head_m[r] - last.head_m[l]);
    const double dgrad = s * (dh[r] - dh[l]);
    for (int k = 0; k < nl; ++k)
      out->u_m_s(k, j) = da2(k, j) - grad * da1(k, j) - dgrad * last.ainv_dz(k, j);
  }
  out->head_m = dh;
  out->eta_m = deta_new;
  out->body_dofs = m.body ? dq : Eigen::VectorXd();

  // 6. The correction step.
  if (m.nonhydrostatic) {
    NonHydrostaticLinearization::Inputs nd;
    nd.u_tilde_m_s = std::move(out->u_m_s);
    nd.u_before_m_s = d.u_m_s;
    nd.w_before_m_s = d.w_m_s.size() ? d.w_m_s : Eigen::MatrixXd(Eigen::MatrixXd::Zero(nl, nc));
    nd.eta_depth_m = deta_depth;
    NonHydrostaticLinearization::Outputs no;
    m.nonhydrostatic->Tangent(nd, &no);
    out->u_m_s = std::move(no.u_m_s);
    out->w_m_s = std::move(no.w_m_s);
    out->head_m += no.eta_change_m;
    out->eta_m += no.eta_change_m;
  }
}

void FlowStepLinearization::Adjoint(const FlowStepOutputs& bar_out, FlowStepInputs* in) const {
  const Impl& m = *impl_;
  // 6. The correction step: `bar` then holds the hydrostatic step's
  // outputs' (the head's and eta's pass through; u's is u~'s).
  FlowStepOutputs corrected;
  NonHydrostaticLinearization::Inputs nh_bar;
  if (m.nonhydrostatic) {
    NonHydrostaticLinearization::Outputs no;
    no.u_m_s = bar_out.u_m_s;
    no.w_m_s = bar_out.w_m_s.size() ? bar_out.w_m_s
                                    : Eigen::MatrixXd(Eigen::MatrixXd::Zero(m.nl(), m.mesh.num_cells()));
    no.eta_change_m = bar_out.head_m + bar_out.eta_m;
    m.nonhydrostatic->Adjoint(no, &nh_bar);
    corrected = bar_out;
    corrected.u_m_s = std::move(nh_bar.u_tilde_m_s);
  }
  const FlowStepOutputs& bar = m.nonhydrostatic ? corrected : bar_out;
  const Mesh& mesh = m.mesh;
  const FlowOptions& o = m.o;
  const FlowStepTrace& tr = *m.trace;
  const FlowState& before = *m.before;
  const int ne = mesh.num_edges(), nc = mesh.num_cells(), nl = o.num_layers;
  const double dt = m.dt, g = o.gravity_m_s2, theta = o.theta, c_fl = m.FlatherC();
  const Eigen::VectorXd& area = m.step.cell_area_m2();
  const Eigen::Vector2d u_ext = m.ExteriorVelocity(), a_f = m.FrameAcceleration();
  *in = ZeroInputs();
  Eigen::Vector2d u_ext_bar = Eigen::Vector2d::Zero(), a_f_bar = Eigen::Vector2d::Zero();
  Eigen::Vector2d sl_ext_bar = Eigen::Vector2d::Zero();
  Eigen::MatrixXd fu_bar = Eigen::MatrixXd::Zero(nl, ne);
  Eigen::VectorXd gamma_bar = Eigen::VectorXd::Zero(ne);
  const int np = static_cast<int>(tr.passes.size());

  // 5. Back-substitution.
  const FlowStepTrace::Pass& last = tr.passes.back();
  Eigen::VectorXd h_bar = bar.head_m, eta_bar = bar.eta_m;
  Eigen::MatrixXd a1_bar = Eigen::MatrixXd::Zero(nl, ne), a2_bar = Eigen::MatrixXd::Zero(nl, ne);
  for (int j = 0; j < ne; ++j) {
    const int l = mesh.edge_cells(j)[0];
    const Eigen::Vector2d& n = mesh.edge_normal(j);
    if (mesh.is_boundary_edge(j)) {
      if (m.Regime(j) == HydrostaticStep::OpenRegime::kWall) continue;
      double un_bar = 0;
      for (int k = 0; k < nl; ++k)
        if (last.dz_m(k, j) > 0) un_bar += bar.u_m_s(k, j);
      if (m.Regime(j) == HydrostaticStep::OpenRegime::kFlather) {
        u_ext_bar += un_bar * n;
        h_bar[l] += c_fl * un_bar;
      } else {
        for (int k = 0; k < nl; ++k) fu_bar(k, j) += un_bar / nl;
        a_f_bar -= dt * un_bar * n;
      }
      continue;
    }
    const int r = mesh.edge_cells(j)[1];
    const double s = g * theta * dt / mesh.edge_delta_m(j);
    const double grad = s * (last.head_m[r] - last.head_m[l]);
    double grad_bar = 0;
    for (int k = 0; k < nl; ++k) {
      a2_bar(k, j) += bar.u_m_s(k, j);
      a1_bar(k, j) -= grad * bar.u_m_s(k, j);
      grad_bar -= last.ainv_dz(k, j) * bar.u_m_s(k, j);
    }
    h_bar[r] += s * grad_bar;
    h_bar[l] -= s * grad_bar;
  }

  // 3-4. Passes in reverse. h_bar, eta_bar: adjoints of the pass's head and
  // eta; a1_bar, a2_bar of its vertical solves.
  std::vector<double> dia(nl), off(nl), work(nl), dz_bar(nl), r1(nl), r2(nl), dia_bar(nl);
  Eigen::VectorXd mu, eta_depth_bar(nc), b_bar;
  for (int p = np - 1; p >= 0; --p) {
    const FlowStepTrace::Pass& tp = tr.passes[p];
    const Impl::PassData& pd = m.passes[p];
    const int qn = m.hull ? m.hull->samples_per_cell : 1;
    // eta = W(H; Psi) / A; psi_bar: the samples' (given plus the body's).
    Eigen::VectorXd psi_bar = Eigen::VectorXd::Zero(in->psi_m.size());
    if (m.hull) {
      for (size_t s = 0; s < m.hull->cells.size(); ++s) {
        const int i = m.hull->cells[s];
        const double e = eta_bar[i] / qn;
        double hb = 0;
        for (int a = 0; a < qn; ++a) {
          if (pd.pressed[s * qn + a]) psi_bar[s * qn + a] += e;
          else hb += e;
        }
        eta_bar[i] = hb;  // now the part that goes to H
      }
    }
    in->psi_m += psi_bar;
    h_bar += eta_bar;
    // K mu = h_bar (K symmetric); with a body the transposed coupled system.
    impl_->FactorOf(p).Solve(h_bar, &mu);
    if (m.body) {
      const CoupledBodyBlock& b = *m.body;
      if (!m.z_ready) {
        Impl& lazy = *impl_;
        lazy.z_cols.resize(nc, b.num_dofs);
        Eigen::VectorXd col;
        for (int a = 0; a < b.num_dofs; ++a) {
          impl_->FactorOf(p).Solve(m.e_rows.row(a).transpose(), &col);
          lazy.z_cols.col(a) = col;
        }
        lazy.z_ready = true;
      }
      const Eigen::VectorXd q_bar = bar.body_dofs + b.psi_sensitivity.transpose() * psi_bar;
      const Eigen::VectorXd mu_b =
          m.schur.transpose().solve(q_bar - m.c_cols.transpose() * mu);
      mu -= m.z_cols * mu_b;
      in->body_rhs = mu_b;
      for (size_t s = 0; s < m.hull->cells.size(); ++s) {
        const int i = m.hull->cells[s];
        for (int a = 0; a < qn; ++a)
          if (pd.pressed[s * qn + a])
            in->psi_m[s * qn + a] -=
                b.pressure_scale * area[i] / qn * b.force_arm.row(s * qn + a).dot(mu_b);
      }
    }
    b_bar = mu;
    if (m.hull)
      for (size_t s = 0; s < m.hull->cells.size(); ++s) {
        const int i = m.hull->cells[s];
        for (int a = 0; a < qn; ++a)
          if (pd.pressed[s * qn + a]) in->psi_m[s * qn + a] -= area[i] / qn * mu[i];
      }
    in->eta_m += area.cwiseProduct(b_bar);
    eta_depth_bar.setZero();
    if (m.nonhydrostatic && p == np - 1) eta_depth_bar = nh_bar.eta_depth_m;
    for (int j = 0; j < ne; ++j) {
      const bool boundary = mesh.is_boundary_edge(j);
      if (boundary && m.Regime(j) == HydrostaticStep::OpenRegime::kWall) continue;
      const double* dz = tp.dz_m.col(j).data();
      const int sens = m.SensitiveLayer(tp, j);
      const double len = mesh.edge_length_m(j);
      const Eigen::Vector2d& n = mesh.edge_normal(j);
      const int l = mesh.edge_cells(j)[0];
      double depth = 0;
      for (int k = 0; k < nl; ++k) {
        depth += dz[k];
        dz_bar[k] = 0.0;
      }
      double flux_old_bar = 0, depth_bar = 0;
      if (boundary) {
        if (m.Regime(j) == HydrostaticStep::OpenRegime::kFlather) {
          const double un_ext = u_ext.dot(n);
          // dT H on the diagonal: -mu_l H_l d(diag), diag = theta dt len depth c.
          depth_bar += -mu[l] * tp.head_m[l] * theta * dt * len * c_fl;
          depth_bar += -theta * dt * len * un_ext * b_bar[l];
          u_ext_bar += -theta * dt * len * depth * b_bar[l] * n;
          flux_old_bar = -(1 - theta) * dt * len * b_bar[l];
        } else {
          const double un = tr.fu_m_s.col(j).mean() - dt * a_f.dot(n);
          const double flux_new_bar = -dt * len * theta * b_bar[l];
          flux_old_bar = -dt * len * (1 - theta) * b_bar[l];
          depth_bar += flux_new_bar * un;
          const double un_bar = flux_new_bar * depth;
          for (int k = 0; k < nl; ++k) fu_bar(k, j) += un_bar / nl;
          a_f_bar -= dt * un_bar * n;
        }
      } else {
        const int r = mesh.edge_cells(j)[1];
        const double delta = mesh.edge_delta_m(j), sponge = m.step.sponge_rate_per_s()[j];
        const double gamma = tr.friction_gamma_m_s[j];
        const double grad_old =
            g * (1 - theta) * dt / delta * (before.head_m[r] - before.head_m[l]);
        const double un_ext = u_ext.dot(n), acc = a_f.dot(n);
        const double flux_bar = b_bar[r] - b_bar[l];
        const double rf_bar = dt * len * theta * flux_bar;
        flux_old_bar = dt * len * (1 - theta) * flux_bar;
        // c_j = g theta^2 dt^2 len / delta q; dT H: -(mu_l - mu_r)(H_l - H_r) dc.
        const double c_bar = -(mu[l] - mu[r]) * (tp.head_m[l] - tp.head_m[r]);
        const double q_bar = g * theta * theta * dt * dt * len / delta * c_bar;
        const double* a1 = tp.ainv_dz.col(j).data();
        const double* a2 = tp.ainv_g_m_s.col(j).data();
        for (int k = 0; k < nl; ++k) {
          r1[k] = a1_bar(k, j) + q_bar * dz[k];
          r2[k] = a2_bar(k, j) + rf_bar * dz[k];
          dz_bar[k] += q_bar * a1[k] + rf_bar * a2[k];
        }
        m.Tridiagonal(tp, j, dia.data(), off.data());
        SolveTridiagonal(nl, off.data(), dia.data(), r1.data(), work.data());
        SolveTridiagonal(nl, off.data(), dia.data(), r2.data(), work.data());
        // A_bar = -(r1 a1^T + r2 a2^T) on the tridiagonal pattern.
        int top = -1;
        for (int k = 0; k < nl; ++k) {
          if (dz[k] > 0) top = k;
          dia_bar[k] = -(r1[k] * a1[k] + r2[k] * a2[k]);
        }
        if (o.vertical_viscosity_m2_s > 0)
          for (int k = 0; k < top; ++k) {
            const double c = dt * o.vertical_viscosity_m2_s / (0.5 * (dz[k] + dz[k + 1]));
            const double off_bar = -(r1[k] * a1[k + 1] + r2[k] * a2[k + 1]) -
                                   (r1[k + 1] * a1[k] + r2[k + 1] * a2[k]);
            const double cb = dia_bar[k] + dia_bar[k + 1] - off_bar;
            const double dd = -cb * c / (dz[k] + dz[k + 1]);
            dz_bar[k] += dd;
            dz_bar[k + 1] += dd;
          }
        gamma_bar[j] += dt * dia_bar[0];
        double grad_old_bar = 0;
        for (int k = 0; k < nl; ++k) {
          if (dz[k] <= 0) continue;
          dz_bar[k] += dia_bar[k] * (1.0 + dt * sponge);
          dz_bar[k] += r1[k];
          const double x = tr.fu_m_s(k, j) - dt * acc + dt * sponge * un_ext - grad_old;
          dz_bar[k] += r2[k] * x;
          const double xb = r2[k] * dz[k];
          fu_bar(k, j) += xb;
          a_f_bar -= dt * xb * n;
          u_ext_bar += dt * sponge * xb * n;
          grad_old_bar -= xb;
        }
        gamma_bar[j] += dt * un_ext * r2[0];
        u_ext_bar += dt * gamma * r2[0] * n;
        const double sg = g * (1 - theta) * dt / delta;
        in->head_m[r] += sg * grad_old_bar;
        in->head_m[l] -= sg * grad_old_bar;
      }
      const bool advected = !boundary && o.AdvectedExplicitFlux();
      for (int k = 0; k < nl; ++k) {
        dz_bar[k] += depth_bar + flux_old_bar * (advected ? tr.fu_m_s(k, j) : before.u_m_s(k, j));
        (advected ? fu_bar(k, j) : in->u_m_s(k, j)) += flux_old_bar * dz[k];
      }
      if (sens >= 0) {
        const double eta_e_bar = dz_bar[sens];
        if (boundary) {
          eta_depth_bar[l] += eta_e_bar;
        } else {
          eta_depth_bar[l] += 0.5 * eta_e_bar;
          eta_depth_bar[mesh.edge_cells(j)[1]] += 0.5 * eta_e_bar;
        }
      }
    }
    // eta_depth = eta^n (pass 0) or (eta^n + eta^{n+1, p-1}) / 2; the earlier
    // pass's head and vertical solves do not reach the later ones.
    h_bar.setZero();
    a1_bar.setZero();
    a2_bar.setZero();
    if (p == 0) {
      in->eta_m += eta_depth_bar;
    } else {
      in->eta_m += 0.5 * eta_depth_bar;
      eta_bar = 0.5 * eta_depth_bar;
    }
  }

  // Chezy: gamma = g |u_b| / C^2, u_b = (c_l + c_r) / 2 + V^n.
  if (o.chezy_m05_s > 0) {
    const double c2 = o.chezy_m05_s * o.chezy_m05_s;
    std::vector<Eigen::Vector2d> cell_bar(nc, Eigen::Vector2d::Zero());
    for (int j = 0; j < ne; ++j) {
      if (mesh.is_boundary_edge(j) || gamma_bar[j] == 0.0) continue;
      const Eigen::Vector2d& ub = tr.bottom_velocity_m_s[j];
      const double nrm = std::hypot(ub.norm(), o.chezy_regularization_m_s);
      in->chezy_m05_s -= 2 * tr.friction_gamma_m_s[j] / o.chezy_m05_s * gamma_bar[j];
      if (nrm <= 0) continue;
      const Eigen::Vector2d ub_bar = gamma_bar[j] * g / (nrm * c2) * ub;
      const auto [l, r] = mesh.edge_cells(j);
      cell_bar[l] += 0.5 * ub_bar;
      cell_bar[r] += 0.5 * ub_bar;
      in->frame_velocity_old_m_s += ub_bar;
    }
    Eigen::VectorXd u0_bar = Eigen::VectorXd::Zero(ne);
    m.step.reconstruction().AddCellVectorsTranspose(cell_bar, u0_bar);
    in->u_m_s.row(0) += u0_bar.transpose();
  }

  // 1-2. Horizontal viscosity, then the semi-Lagrangian term.
  Eigen::MatrixXd fu_total_bar = fu_bar;
  if (o.horizontal_viscosity_m2_s > 0) {
    const int sub = m.step.ViscositySubsteps(dt);
    const double c = dt / sub * o.horizontal_viscosity_m2_s;
    Eigen::VectorXd gk(ne);
    for (int k = 0; k < nl; ++k) {
      for (int j = 0; j < ne; ++j) gk[j] = mesh.is_boundary_edge(j) ? 0.0 : fu_bar(k, j);
      in->u_m_s.row(k) -= gk.transpose();
      for (int s = 0; s < sub; ++s) gk += c * (m.viscosity_transpose * gk);
      in->u_m_s.row(k) += gk.transpose();
    }
  }
  if (m.maccormack()) {
    Eigen::MatrixXd hat_bar;
    m.MacCormackAdjoint(fu_total_bar, &hat_bar, &in->u_m_s);
    m.SemiLagrangianAdjoint(hat_bar, &in->u_m_s, &sl_ext_bar);
  } else {
    m.SemiLagrangianAdjoint(fu_total_bar, &in->u_m_s, &sl_ext_bar);
  }
  in->frame_velocity_old_m_s -= sl_ext_bar;
  // u_ext = -V^{n+1}; a_f = (V^{n+1} - V^n) / dt.
  in->frame_velocity_new_m_s += -u_ext_bar + a_f_bar / dt;
  in->frame_velocity_old_m_s -= a_f_bar / dt;
  if (m.nonhydrostatic) {
    in->u_m_s += nh_bar.u_before_m_s;
    in->w_m_s = std::move(nh_bar.w_before_m_s);
  }
}

}  // namespace rowflow::adjoint
