#include "adjoint/nonhydrostatic_linearization.h"

#include <fmt/format.h>

#include <stdexcept>

namespace rowflow::adjoint {

struct NonHydrostaticLinearization::Impl {
  Impl(const HydrostaticStep& s)
      : step(s), mesh(s.mesh()), o(s.options()), sampler(s.mesh(), s.locator()),
        solver(s.mesh(), s.options(), s.cell_area_m2()) {
    node_area.setZero(mesh.num_nodes());
    for (int i = 0; i < mesh.num_cells(); ++i)
      for (int n : mesh.cell_nodes(i)) node_area[n] += mesh.cell_area_m2(i);
  }

  const HydrostaticStep& step;
  const Mesh& mesh;
  const FlowOptions& o;
  CellFieldSampler sampler;
  // S of the linearized step: its own pattern and kept factor (the forward
  // step's has moved on by the time the reverse sweep comes back).
  mutable NonHydrostaticCorrection solver;
  mutable int iterations = 0;
  Eigen::VectorXd node_area;  // sum of the adjacent cells' areas (CellFieldSampler's weights)

  // The linearization point.
  double dt = 0.0;
  const FlowStepTrace* trace = nullptr;
  const Eigen::MatrixXd* dz_edge = nullptr;
  std::vector<char> no_contact;
  Eigen::MatrixXd du_q;                // G_u q: the forward correction of u
  std::vector<Eigen::VectorXd> nodal;  // per layer: nodal values of the layer mean of w^n
  std::vector<int> edge_layer, cell_layer;  // the layer holding the surface, or -1
  // MacCormack's round trip of w (flow.semi_lagrangian = "maccormack"):
  // per layer, the nodal values of w^ (the sampled values before it).
  bool maccormack = false;
  std::vector<Eigen::VectorXd> hat_nodal;

  // The sampler's P1 value of nodal field `nodal` at `x` in `cell`.
  double Interpolate(const Eigen::VectorXd& nodal, int cell, const Eigen::Vector2d& x) const {
    const Eigen::Vector3d b = step.locator().Barycentric(cell, x);
    const auto& tn = mesh.cell_nodes(cell);
    return b[0] * nodal[tn[0]] + b[1] * nodal[tn[1]] + b[2] * nodal[tn[2]];
  }
  // Adds NodalValues^T nodal_bar to cell_bar (CellFieldSampler's area weights).
  void AddNodalValuesTranspose(const Eigen::VectorXd& nodal_bar, Eigen::VectorXd* cell_bar) const {
    for (int i = 0; i < mesh.num_cells(); ++i)
      for (int n : mesh.cell_nodes(i)) (*cell_bar)[i] += mesh.cell_area_m2(i) * nodal_bar[n] / node_area[n];
  }

  int nl() const { return o.num_layers; }
  NonHydrostaticCorrection::Input SolverInput() const {
    NonHydrostaticCorrection::Input in;
    in.dt_s = dt;
    in.dz_edge_m = dz_edge;
    in.dz_cell_m = &trace->nonhydrostatic.dz_cell_m;
    in.contact = &no_contact;
    in.theta = o.theta;
    return in;
  }
  void Solve(const Eigen::MatrixXd& c, Eigen::MatrixXd* q) const {
    NonHydrostaticSummary summary;
    if (!solver.SolvePressure(SolverInput(), c, nullptr, q, &summary))
      throw std::runtime_error("the correction step's linearization: " + summary.message);
    iterations += summary.cg_iterations;
  }
};

NonHydrostaticLinearization::NonHydrostaticLinearization(const HydrostaticStep& step) {
  const FlowOptions& o = step.options();
  if (!o.nonhydrostatic())
    throw std::invalid_argument("NonHydrostaticLinearization: the step runs flow.pressure = \"" + o.pressure + "\"");
  if (o.nonhydrostatic_hull != "split")
    throw std::invalid_argument(
        "the flow step's linearization does not differentiate flow.nonhydrostatic_hull = \"" +
        o.nonhydrostatic_hull + "\" (experimental); use \"split\"");
  impl_ = std::make_unique<Impl>(step);
}

NonHydrostaticLinearization::~NonHydrostaticLinearization() = default;

int NonHydrostaticLinearization::solve_iterations() const { return impl_->iterations; }

bool NonHydrostaticLinearization::Linearize(double dt, const FlowState& before, const FlowStepTrace& trace,
                                            std::string* message) {
  Impl& m = *impl_;
  const int nc = m.mesh.num_cells(), ne = m.mesh.num_edges(), nl = m.nl();
  const FlowStepTrace::NonHydrostatic& t = trace.nonhydrostatic;
  if (trace.passes.empty() || t.u_m_s.cols() != ne || t.dz_cell_m.cols() != nc ||
      t.q_m2_s2.rows() != nl + 1 || static_cast<int>(t.foot_cell.size()) != nl * nc ||
      before.w_m_s.rows() != nl || before.w_m_s.cols() != nc) {
    *message = "the trace has no correction step (HydrostaticStep::Advance with flow.pressure = \"nonhydrostatic\" fills it)";
    return false;
  }
  m.dt = dt;
  m.trace = &trace;
  m.dz_edge = &trace.passes.back().dz_m;
  m.no_contact.assign(nc, 0);
  m.du_q = m.solver.PressureVelocity(*m.dz_edge, dt, t.q_m2_s2);
  m.nodal.resize(nl);
  Eigen::VectorXd wk(nc);
  for (int k = 0; k < nl; ++k) {
    for (int i = 0; i < nc; ++i) wk[i] = 0.5 * ((k > 0 ? before.w_m_s(k - 1, i) : 0.0) + before.w_m_s(k, i));
    m.nodal[k] = m.sampler.NodalValues(wk);
  }
  m.maccormack = m.o.semi_lagrangian == "maccormack";
  if (m.maccormack) {
    if (t.w_hat_m_s.rows() != nl || static_cast<int>(t.forward_foot_cell.size()) != nl * nc) {
      *message = "the trace has no MacCormack round trip of w (HydrostaticStep::Advance fills it)";
      return false;
    }
    m.hat_nodal.resize(nl);
    for (int k = 0; k < nl; ++k) m.hat_nodal[k] = m.sampler.NodalValues(t.w_hat_m_s.row(k).transpose());
  }
  const Eigen::VectorXd& eta_depth = trace.passes.back().eta_depth_m;
  m.edge_layer.resize(ne);
  for (int j = 0; j < ne; ++j)
    m.edge_layer[j] = m.step.SurfaceLayer(m.dz_edge->col(j).data(), m.step.EdgeSurface(eta_depth, j));
  m.cell_layer.resize(nc);
  for (int i = 0; i < nc; ++i) m.cell_layer[i] = m.step.SurfaceLayer(t.dz_cell_m.col(i).data(), eta_depth[i]);
  return true;
}

void NonHydrostaticLinearization::Tangent(const Inputs& d, Outputs* out) const {
  const Impl& m = *impl_;
  const Mesh& mesh = m.mesh;
  const FlowStepTrace::NonHydrostatic& t = m.trace->nonhydrostatic;
  const NonHydrostaticCorrection& c = m.solver;
  const int nc = mesh.num_cells(), ne = mesh.num_edges(), nl = m.nl();
  const double dt = m.dt;
  const Eigen::MatrixXd& dz_e = *m.dz_edge;
  const Eigen::MatrixXd& dz_c = t.dz_cell_m;
  const Eigen::MatrixXd& q = t.q_m2_s2;
  // Layer thicknesses.
  Eigen::MatrixXd ddz_e = Eigen::MatrixXd::Zero(nl, ne), ddz_c = Eigen::MatrixXd::Zero(nl, nc);
  for (int j = 0; j < ne; ++j)
    if (m.edge_layer[j] >= 0) ddz_e(m.edge_layer[j], j) = m.step.EdgeSurface(d.eta_depth_m, j);
  for (int i = 0; i < nc; ++i)
    if (m.cell_layer[i] >= 0) ddz_c(m.cell_layer[i], i) = d.eta_depth_m[i];
  // The predictor wbar~ (HydrostaticStep::Advance, step 6), plus the
  // pressure velocity's change with dz_c: dt (q_k+1 - q_k) ddz_c / dz_c^2.
  Eigen::MatrixXd dwb(nl, nc);
  std::vector<Eigen::Vector2d> dcell;
  Eigen::VectorXd dwk(nc);
  for (int k = 0; k < nl; ++k) {
    for (int i = 0; i < nc; ++i) dwk[i] = 0.5 * ((k > 0 ? d.w_before_m_s(k - 1, i) : 0.0) + d.w_before_m_s(k, i));
    const Eigen::VectorXd dnodal = m.sampler.NodalValues(dwk);
    const Eigen::VectorXd duk = d.u_before_m_s.row(k).transpose();
    m.step.reconstruction().CellVectors(duk, &dcell);
    Eigen::VectorXd dhat = Eigen::VectorXd::Zero(nc);
    for (int i = 0; i < nc; ++i) {
      const int f = t.foot_cell[k * nc + i];
      if (f >= 0)
        dhat[i] = m.Interpolate(dnodal, f, t.foot_m[k * nc + i]) -
                  dt * m.sampler.Gradient(m.nodal[k], f).dot(dcell[i]);
    }
    Eigen::VectorXd dv = dhat;
    if (m.maccormack) {
      // w = w^ + (w_k - w~) / 2, w~ = P1(w^) at x_i + dt c_i(u).
      const Eigen::VectorXd dhat_nodal = m.sampler.NodalValues(dhat);
      for (int i = 0; i < nc; ++i) {
        const int f = t.forward_foot_cell[k * nc + i];
        if (f < 0) continue;
        const double dtilde = m.Interpolate(dhat_nodal, f, t.forward_foot_m[k * nc + i]) +
                              dt * m.sampler.Gradient(m.hat_nodal[k], f).dot(dcell[i]);
        dv[i] = dhat[i] + 0.5 * (dwk[i] - dtilde);
      }
    }
    for (int i = 0; i < nc; ++i)
      dwb(k, i) = dv[i] / (1.0 + dt * m.step.sponge_cell_rate_per_s()[i]) +
                  dt * (q(k + 1, i) - q(k, i)) * ddz_c(k, i) / (dz_c(k, i) * dz_c(k, i));
  }
  // The pressure's change and the outputs.
  // D(ddz_e, u^{n+1}): the thicknesses' share of both the constraints and w^{n+1}.
  const Eigen::MatrixXd d_thickness = c.LayerDivergence(ddz_e, t.u_m_s);
  const Eigen::MatrixXd r = c.Residual(c.LayerDivergence(dz_e, d.u_tilde_m_s) + d_thickness, dwb);
  Eigen::MatrixXd dq;
  m.Solve(r, &dq);
  const Eigen::MatrixXd ddu = c.PressureVelocity(dz_e, dt, dq);
  out->u_m_s = d.u_tilde_m_s + ddu;
  out->w_m_s = c.VerticalVelocityOf(d_thickness + c.LayerDivergence(dz_e, out->u_m_s));
  const Eigen::MatrixXd dec = c.LayerDivergence(ddz_e, m.du_q) + c.LayerDivergence(dz_e, ddu);
  const Eigen::VectorXd& area = m.step.cell_area_m2();
  out->eta_change_m.resize(nc);
  for (int i = 0; i < nc; ++i) out->eta_change_m[i] = -m.o.theta * dt * dec.col(i).sum() / area[i];
}

void NonHydrostaticLinearization::Adjoint(const Outputs& bar, Inputs* in) const {
  const Impl& m = *impl_;
  const Mesh& mesh = m.mesh;
  const FlowStepTrace::NonHydrostatic& t = m.trace->nonhydrostatic;
  const NonHydrostaticCorrection& c = m.solver;
  const int nc = mesh.num_cells(), ne = mesh.num_edges(), nn = mesh.num_nodes(), nl = m.nl();
  const double dt = m.dt;
  const Eigen::MatrixXd& dz_e = *m.dz_edge;
  const Eigen::MatrixXd& dz_c = t.dz_cell_m;
  const Eigen::MatrixXd& q = t.q_m2_s2;
  const Eigen::VectorXd& area = m.step.cell_area_m2();
  Eigen::MatrixXd dz_e_bar = Eigen::MatrixXd::Zero(nl, ne);
  // w^{n+1} = V(D(ddz_e, u^{n+1}) + D(dz_e, du^{n+1})).
  Eigen::MatrixXd u_bar = bar.u_m_s;
  Eigen::MatrixXd g = c.LayerDivergenceTranspose(c.VerticalVelocityTranspose(bar.w_m_s));
  u_bar += dz_e.cwiseProduct(g);
  dz_e_bar += t.u_m_s.cwiseProduct(g);
  // The change of eta.
  Eigen::MatrixXd dec_bar(nl, nc);
  for (int i = 0; i < nc; ++i) dec_bar.col(i).setConstant(-m.o.theta * dt * bar.eta_change_m[i] / area[i]);
  g = c.LayerDivergenceTranspose(dec_bar);
  dz_e_bar += m.du_q.cwiseProduct(g);
  const Eigen::MatrixXd ddu_bar = u_bar + dz_e.cwiseProduct(g);
  // u^{n+1} = u~ + G_u dq; dq = -S^-1 r / dt.
  Eigen::MatrixXd u_tilde_bar = u_bar;
  Eigen::MatrixXd r_bar;
  m.Solve(c.PressureVelocityTranspose(dz_e, dt, ddu_bar), &r_bar);
  Eigen::MatrixXd d_bar, dwb_bar;
  c.ResidualTranspose(r_bar, &d_bar, &dwb_bar);
  g = c.LayerDivergenceTranspose(d_bar);
  u_tilde_bar += dz_e.cwiseProduct(g);
  dz_e_bar += t.u_m_s.cwiseProduct(g);
  // The predictor.
  in->u_tilde_m_s = std::move(u_tilde_bar);
  in->u_before_m_s = Eigen::MatrixXd::Zero(nl, ne);
  in->w_before_m_s = Eigen::MatrixXd::Zero(nl, nc);
  in->eta_depth_m = Eigen::VectorXd::Zero(nc);
  Eigen::MatrixXd dz_c_bar = Eigen::MatrixXd::Zero(nl, nc);
  Eigen::VectorXd nodal_bar(nn), uk_bar(ne);
  std::vector<Eigen::Vector2d> cell_bar;
  Eigen::VectorXd hat_bar(nc), wk_bar(nc), hat_nodal_bar(nn);
  for (int k = 0; k < nl; ++k) {
    nodal_bar.setZero();
    cell_bar.assign(nc, Eigen::Vector2d::Zero());
    wk_bar.setZero();
    for (int i = 0; i < nc; ++i) {
      const double wb = dwb_bar(k, i);
      dz_c_bar(k, i) += dt * (q(k + 1, i) - q(k, i)) * wb / (dz_c(k, i) * dz_c(k, i));
      hat_bar[i] = wb / (1.0 + dt * m.step.sponge_cell_rate_per_s()[i]);
    }
    if (m.maccormack) {
      hat_nodal_bar.setZero();
      for (int i = 0; i < nc; ++i) {
        const int f = t.forward_foot_cell[k * nc + i];
        if (f < 0) continue;
        const double v_bar = hat_bar[i];
        wk_bar[i] += 0.5 * v_bar;
        const double tilde_bar = -0.5 * v_bar;
        const Eigen::Vector3d b = m.step.locator().Barycentric(f, t.forward_foot_m[k * nc + i]);
        const auto& tn = mesh.cell_nodes(f);
        for (int a = 0; a < 3; ++a) hat_nodal_bar[tn[a]] += b[a] * tilde_bar;
        cell_bar[i] += dt * tilde_bar * m.sampler.Gradient(m.hat_nodal[k], f);
      }
      m.AddNodalValuesTranspose(hat_nodal_bar, &hat_bar);
    }
    for (int i = 0; i < nc; ++i) {
      const int f = t.foot_cell[k * nc + i];
      if (f < 0) continue;
      const double v_bar = hat_bar[i];
      const Eigen::Vector3d b = m.step.locator().Barycentric(f, t.foot_m[k * nc + i]);
      const auto& tn = mesh.cell_nodes(f);
      for (int a = 0; a < 3; ++a) nodal_bar[tn[a]] += b[a] * v_bar;
      cell_bar[i] -= dt * v_bar * m.sampler.Gradient(m.nodal[k], f);
    }
    // NodalValues^T, then the layer mean of w^n.
    m.AddNodalValuesTranspose(nodal_bar, &wk_bar);
    for (int i = 0; i < nc; ++i) {
      if (k > 0) in->w_before_m_s(k - 1, i) += 0.5 * wk_bar[i];
      in->w_before_m_s(k, i) += 0.5 * wk_bar[i];
    }
    uk_bar.setZero();
    m.step.reconstruction().AddCellVectorsTranspose(cell_bar, uk_bar);
    in->u_before_m_s.row(k) += uk_bar.transpose();
  }
  // Layer thicknesses.
  for (int i = 0; i < nc; ++i)
    if (m.cell_layer[i] >= 0) in->eta_depth_m[i] += dz_c_bar(m.cell_layer[i], i);
  for (int j = 0; j < ne; ++j) {
    if (m.edge_layer[j] < 0) continue;
    const double e = dz_e_bar(m.edge_layer[j], j);
    const auto& cells = mesh.edge_cells(j);
    if (cells[1] < 0) {
      in->eta_depth_m[cells[0]] += e;
    } else {
      in->eta_depth_m[cells[0]] += 0.5 * e;
      in->eta_depth_m[cells[1]] += 0.5 * e;
    }
  }
}

}  // namespace rowflow::adjoint
