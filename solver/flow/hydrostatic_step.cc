#include "solver/flow/hydrostatic_step.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

namespace rowflow {

namespace {

// Solves the tridiagonal system (sub, diag, super) x = rhs in place
// (Thomas algorithm; the matrices here are diagonally dominant).
void SolveTridiagonal(int n, const double* sub, const double* diag, const double* sup,
                      double* rhs, double* work) {
  work[0] = sup[0] / diag[0];
  rhs[0] /= diag[0];
  for (int k = 1; k < n; ++k) {
    const double m = diag[k] - sub[k] * work[k - 1];
    work[k] = k + 1 < n ? sup[k] / m : 0.0;
    rhs[k] = (rhs[k] - sub[k] * rhs[k - 1]) / m;
  }
  for (int k = n - 2; k >= 0; --k) rhs[k] -= work[k] * rhs[k + 1];
}

}  // namespace

HydrostaticStep::HydrostaticStep(const Mesh& mesh, const FlowOptions& flow,
                                 const ContactSolverOptions& contact)
    : mesh_(mesh),
      options_(flow),
      locator_(mesh),
      reconstruction_(mesh),
      semi_lagrangian_(mesh, locator_, reconstruction_, flow.backtrack_courant,
                       flow.max_backtrack_substeps, flow.SemiLagrangianDefectWeight(),
                       flow.semi_lagrangian == "maccormack"),
      wave_operator_(mesh),
      contact_(ConstrainedElevationSolver::Create(contact, mesh)),
      cell_sampler_(mesh, locator_) {
  std::string error;
  if (!flow.IsValid(&error)) throw std::invalid_argument(error);
  area_.resize(mesh.num_cells());
  for (int i = 0; i < mesh.num_cells(); ++i) area_[i] = mesh.cell_area_m2(i);
  if (flow.nonhydrostatic()) nonhydrostatic_ = std::make_unique<NonHydrostaticCorrection>(mesh, flow, area_);
  elevation_sponge_ = !flow.nonhydrostatic();
  const int nl = flow.num_layers;
  layer_bottom_m_.resize(nl);
  for (int k = 0; k < nl; ++k) layer_bottom_m_[k] = -flow.depth_m + k * flow.depth_m / nl;
  // Sponge: rate from the distance to the nearest open boundary edge, at
  // edge midpoints (momentum) and cell centroids (elevation).
  sponge_rate_per_s_.assign(mesh.num_edges(), 0.0);
  sponge_cell_rate_per_s_.assign(mesh.num_cells(), 0.0);
  if (flow.sponge_width_m > 0) {
    std::vector<int> open;
    for (int j = 0; j < mesh.num_edges(); ++j)
      if (mesh.is_boundary_edge(j) && mesh.edge_boundary_kind(j) == BoundaryKind::kOpen)
        open.push_back(j);
    auto rate = [&](const Eigen::Vector2d& x) {
      double d = std::numeric_limits<double>::infinity();
      for (int b : open) {
        const Eigen::Vector2d p = mesh.node(mesh.edge_nodes(b)[0]);
        const Eigen::Vector2d q = mesh.node(mesh.edge_nodes(b)[1]);
        const double t = std::clamp((x - p).dot(q - p) / (q - p).squaredNorm(), 0.0, 1.0);
        d = std::min(d, (x - (p + t * (q - p))).norm());
      }
      if (d >= flow.sponge_width_m) return 0.0;
      const double s = (flow.sponge_width_m - d) / flow.sponge_width_m;
      return flow.sponge_rate_per_s * s * s;
    };
    for (int j = 0; j < mesh.num_edges(); ++j) sponge_rate_per_s_[j] = rate(mesh.edge_midpoint(j));
    for (int i = 0; i < mesh.num_cells(); ++i) sponge_cell_rate_per_s_[i] = rate(mesh.cell_centroid(i));
  }
  // The horizontal viscosity's vector Laplacian lap(u) = grad(div u) -
  // curl(zeta) of C-grid schemes, as one matrix on the edge velocities: the
  // divergence per cell from the fluxes (D), the vorticity per vertex from
  // the circulation around its dual (Voronoi) cell, whose sides are the dual
  // edges along n_j (Z: interior vertices only, free slip at walls sets
  // zeta = 0 on the boundary), then per interior edge the difference of
  // div across it over delta_j minus that of zeta along it over L_j.
  {
    const int nc = mesh.num_cells(), ne = mesh.num_edges(), nn = mesh.num_nodes();
    std::vector<double> dual_area(nn, 0.0);
    std::vector<std::array<double, 2>> circulation_sign(ne, {0.0, 0.0});
    std::vector<bool> on_boundary(nn, false);
    for (int j = 0; j < ne; ++j)
      if (mesh.is_boundary_edge(j))
        for (int v : mesh.edge_nodes(j)) on_boundary[v] = true;
    for (int j = 0; j < ne; ++j) {
      const Eigen::Vector2d& n = mesh.edge_normal(j);
      const Eigen::Vector2d t_hat(-n.y(), n.x());
      for (int e = 0; e < 2; ++e) {
        const int v = mesh.edge_nodes(j)[e];
        circulation_sign[j][e] = (mesh.node(v) - mesh.edge_midpoint(j)).dot(t_hat) > 0 ? 1.0 : -1.0;
        if (!on_boundary[v] && !mesh.is_boundary_edge(j))
          dual_area[v] += 0.25 * mesh.edge_length_m(j) * mesh.edge_delta_m(j);
      }
    }
    using Triplets = std::vector<Eigen::Triplet<double>>;
    Triplets d, z, gd, gz;
    for (int i = 0; i < nc; ++i)
      for (int a = 0; a < 3; ++a) {
        const int j = mesh.cell_edge(i, a);
        d.emplace_back(i, j, mesh.cell_edge_sign(i, a) * mesh.edge_length_m(j) / area_[i]);
      }
    for (int j = 0; j < ne; ++j) {
      if (mesh.is_boundary_edge(j)) continue;
      const auto& en = mesh.edge_nodes(j);
      for (int e = 0; e < 2; ++e)
        if (!on_boundary[en[e]] && dual_area[en[e]] > 0)
          z.emplace_back(en[e], j, circulation_sign[j][e] * mesh.edge_delta_m(j) / dual_area[en[e]]);
      const auto [l, r] = mesh.edge_cells(j);
      gd.emplace_back(j, r, 1.0 / mesh.edge_delta_m(j));
      gd.emplace_back(j, l, -1.0 / mesh.edge_delta_m(j));
      // d zeta / d t_hat, t_hat = n rotated +90 deg: from the node on the
      // -t_hat side to the one on the +t_hat side.
      const double s1 = circulation_sign[j][1] > 0 ? 1.0 : -1.0;
      gz.emplace_back(j, en[1], s1 / mesh.edge_length_m(j));
      gz.emplace_back(j, en[0], -s1 / mesh.edge_length_m(j));
    }
    Eigen::SparseMatrix<double> dm(nc, ne), zm(nn, ne), gdm(ne, nc), gzm(ne, nn);
    dm.setFromTriplets(d.begin(), d.end());
    zm.setFromTriplets(z.begin(), z.end());
    gdm.setFromTriplets(gd.begin(), gd.end());
    gzm.setFromTriplets(gz.begin(), gz.end());
    viscosity_laplacian_ = gdm * dm - gzm * zm;
    viscosity_laplacian_.makeCompressed();
  }
  min_delta_m_ = std::numeric_limits<double>::infinity();
  for (int j = 0; j < mesh.num_edges(); ++j)
    if (!mesh.is_boundary_edge(j)) min_delta_m_ = std::min(min_delta_m_, mesh.edge_delta_m(j));
  dz_.resize(nl, mesh.num_edges());
  ainv_dz_.resize(nl, mesh.num_edges());
  ainv_g_.resize(nl, mesh.num_edges());
}

int HydrostaticStep::ViscositySubsteps(double dt) const {
  // Explicit, sub-cycled so that nu dt_sub / delta_min^2 <= 0.1 (the right
  // triangles closing a rectangle have dual edges of a quarter of the
  // spacing, where a single explicit step would be unstable).
  return std::max(1, static_cast<int>(std::ceil(options_.horizontal_viscosity_m2_s * dt /
                                                 (0.1 * min_delta_m_ * min_delta_m_))));
}

void HydrostaticStep::LayerThickness(double eta_edge, double* dz) const {
  const int nl = options_.num_layers;
  for (int k = 0; k < nl; ++k) {
    const double top = k + 1 < nl ? std::min(layer_bottom_m_[k + 1], eta_edge) : eta_edge;
    dz[k] = std::max(0.0, top - layer_bottom_m_[k]);
  }
}

int HydrostaticStep::SurfaceLayer(const double* dz, double surface) const {
  const int nl = options_.num_layers;
  for (int k = nl - 1; k >= 0; --k) {
    if (dz[k] <= 0) continue;
    return (k == nl - 1 || surface < layer_bottom_m_[k + 1]) ? k : -1;
  }
  return -1;
}

HydrostaticStep::OpenRegime HydrostaticStep::OpenBoundaryRegime(
    int j, const Eigen::Vector2d& u_ext) const {
  if (mesh_.edge_boundary_kind(j) == BoundaryKind::kWall) return OpenRegime::kWall;
  const double un = u_ext.dot(mesh_.edge_normal(j));
  const double c = std::sqrt(options_.gravity_m_s2 * options_.depth_m);
  if (un >= c) return OpenRegime::kSupercriticalOutflow;
  return OpenRegime::kFlather;
}

double HydrostaticStep::BoundaryVelocity(int j, const Eigen::Vector2d& u_ext,
                                         const Eigen::Vector2d& frame_accel, double dt,
                                         double flather_term) const {
  const Eigen::Vector2d& n = mesh_.edge_normal(j);
  switch (OpenBoundaryRegime(j, u_ext)) {
    case OpenRegime::kWall: return 0.0;
    case OpenRegime::kFlather: return u_ext.dot(n) + flather_term;
    case OpenRegime::kSupercriticalOutflow: {
      // Depth-mean of the traced layer velocities, with the frame force.
      double s = 0.0;
      for (int k = 0; k < options_.num_layers; ++k) s += fu_(k, j);
      return s / options_.num_layers - dt * frame_accel.dot(n);
    }
  }
  return 0.0;
}

double HydrostaticStep::EdgeSurface(const Eigen::VectorXd& eta, int j) const {
  const auto& c = mesh_.edge_cells(j);
  return c[1] < 0 ? eta[c[0]] : 0.5 * (eta[c[0]] + eta[c[1]]);
}

FlowState HydrostaticStep::MakeRestState(double level_m, const HullSamples* hull,
                                         const Eigen::Vector2d& frame_velocity) const {
  FlowState s;
  const int nc = mesh_.num_cells(), ne = mesh_.num_edges(), nl = options_.num_layers;
  s.head_m = Eigen::VectorXd::Constant(nc, level_m);
  ElevationProblem p;
  p.area_m2 = &area_;
  p.hull = hull;
  p.gravity_m_s2 = options_.gravity_m_s2;
  EtaLambdaFromHead(p, s.head_m, &s.eta_m, &s.lambda_m2_s2);
  s.u_m_s = Eigen::MatrixXd::Zero(nl, ne);
  std::vector<double> dz(nl);
  for (int j = 0; j < ne; ++j) {
    if (mesh_.is_boundary_edge(j) && mesh_.edge_boundary_kind(j) == BoundaryKind::kWall) continue;
    LayerThickness(EdgeSurface(s.eta_m, j), dz.data());
    const double un = -frame_velocity.dot(mesh_.edge_normal(j));
    for (int k = 0; k < nl; ++k) s.u_m_s(k, j) = dz[k] > 0 ? un : 0.0;
  }
  s.w_m_s = Eigen::MatrixXd::Zero(nl, nc);
  if (options_.nonhydrostatic()) s.q_m2_s2 = Eigen::MatrixXd::Zero(nl + 1, nc);
  return s;
}

bool HydrostaticStep::Advance(double dt, const HullSamples* hull, const FrameMotion& frame,
                              FlowState* state, StepDiagnostics* diag,
                              const Eigen::VectorXd* head_guess, BodyCoupling* body,
                              FlowStepTrace* trace) {
  *diag = StepDiagnostics();
  const FlowOptions& o = options_;
  const int ne = mesh_.num_edges(), nc = mesh_.num_cells(), nl = o.num_layers;
  const double g = o.gravity_m_s2, theta = o.theta;
  const double c_flather = std::sqrt(g / o.depth_m);
  const Eigen::Vector2d u_ext = -frame.velocity_new_m_s;  // undisturbed water, frame-relative
  const Eigen::Vector2d frame_accel = (frame.velocity_new_m_s - frame.velocity_old_m_s) / dt;
  const Eigen::MatrixXd& u = state->u_m_s;
  const Eigen::VectorXd& head = state->head_m;

  // 1. Semi-Lagrangian term u^n(X^n) . n (eq. 7) and cell vectors at t^n;
  //    foot points outside omega see the exterior state at t^n.
  std::vector<std::vector<Eigen::Vector2d>> cell_vectors;
  semi_lagrangian_.Advect(u, -frame.velocity_old_m_s, dt, &fu_, &cell_vectors,
                          trace ? &trace->characteristics : nullptr);
  if (trace) {
    trace->bottom_velocity_m_s.assign(ne, Eigen::Vector2d::Zero());
    trace->friction_gamma_m_s = Eigen::VectorXd::Zero(ne);
    trace->boundary_regime.assign(ne, -1);
    for (int j = 0; j < ne; ++j)
      if (mesh_.is_boundary_edge(j))
        trace->boundary_regime[j] = static_cast<signed char>(OpenBoundaryRegime(j, u_ext));
    trace->passes.clear();
  }

  // 2. Explicit horizontal viscosity nu_h lap(u) . n (viscosity_laplacian).
  if (o.horizontal_viscosity_m2_s > 0) {
    const int sub = ViscositySubsteps(dt);
    const double c = dt / sub * o.horizontal_viscosity_m2_s;
    Eigen::VectorXd uk(ne);
    for (int k = 0; k < nl; ++k) {
      uk = u.row(k).transpose();
      for (int pass = 0; pass < sub; ++pass) uk += c * (viscosity_laplacian_ * uk);
      for (int j = 0; j < ne; ++j)
        if (!mesh_.is_boundary_edge(j)) fu_(k, j) += uk[j] - u(k, j);
    }
  }

  if (trace) trace->fu_m_s = fu_;

  // 3-4 are repeated `surface_iterations` times: pass 0 takes the layer
  // thicknesses (the flux areas) from eta^n, later passes from
  // (eta^n + eta^{n+1}) / 2 of the previous pass. That makes the transport of
  // eta by the mean flow centred in time (explicit in a single pass, which
  // slows short waves in a strong stream such as the boat-fixed frame's).
  Eigen::VectorXd head_new = head_guess ? *head_guess : head;
  Eigen::VectorXd eta_new = state->eta_m, lambda_new = state->lambda_m2_s2;
  Eigen::VectorXd eta_depth = state->eta_m;
  Eigen::VectorXd eta_depth_last;  // the last pass's (its flux areas are dz_)
  ContactStepSummary contact_total;
  for (int pass = 0; pass < o.surface_iterations; ++pass) {
  // 3. Per-edge vertical systems: dz, A^{-1} dZ, A^{-1} G; assemble T and b.
  wave_operator_.SetZero();
  ElevationProblem problem;
  problem.wave_operator = &wave_operator_;
  problem.area_m2 = &area_;
  problem.hull = hull;
  problem.body = body;
  problem.gravity_m_s2 = g;
  problem.rhs_m3 = area_.cwiseProduct(state->eta_m);
  std::vector<double> sub(nl), dia(nl), sup(nl), rhs1(nl), rhs2(nl), work(nl);
  const double chezy2 = o.chezy_m05_s * o.chezy_m05_s;
  for (int j = 0; j < ne; ++j) {
    double* dz = dz_.col(j).data();
    LayerThickness(EdgeSurface(eta_depth, j), dz);
    double depth = 0.0;
    for (int k = 0; k < nl; ++k) depth += dz[k];
    if (depth < o.min_depth_m) {
      diag->message = fmt::format(
          "water column at edge {} ({:.4g}, {:.4g}) m is {:.3g} m deep (min {} m): the hull "
          "touches the bottom",
          j, mesh_.edge_midpoint(j).x(), mesh_.edge_midpoint(j).y(), depth, o.min_depth_m);
      return false;
    }
    const double len = mesh_.edge_length_m(j);
    const int l = mesh_.edge_cells(j)[0];
    const bool boundary = mesh_.is_boundary_edge(j);
    const Eigen::MatrixXd& u_explicit = !boundary && o.AdvectedExplicitFlux() ? fu_ : u;
    double flux_old = 0.0;
    for (int k = 0; k < nl; ++k) flux_old += dz[k] * u_explicit(k, j);
    if (boundary) {
      ainv_dz_.col(j).setZero();
      ainv_g_.col(j).setZero();
      switch (OpenBoundaryRegime(j, u_ext)) {
        case OpenRegime::kWall:
          break;
        case OpenRegime::kFlather: {
          // flux^{n+1} = L D (u_ext.n + c H_l^{n+1}), implicit in H.
          const double un_ext = u_ext.dot(mesh_.edge_normal(j));
          wave_operator_.AddDiagonal(l, theta * dt * len * depth * c_flather);
          problem.rhs_m3[l] -=
              theta * dt * len * depth * un_ext + (1 - theta) * dt * len * flux_old;
          break;
        }
        case OpenRegime::kSupercriticalOutflow: {
          // Both characteristics leave: the normal velocity is carried out
          // from inside (eq. 7 at the boundary midpoint); explicit flux.
          const double un = BoundaryVelocity(j, u_ext, frame_accel, dt, 0.0);
          double flux_new = 0.0;
          for (int k = 0; k < nl; ++k) flux_new += dz[k] * un;
          problem.rhs_m3[l] -= dt * len * (theta * flux_new + (1 - theta) * flux_old);
          break;
        }
      }
      continue;
    }
    const int r = mesh_.edge_cells(j)[1];
    const Eigen::Vector2d& n = mesh_.edge_normal(j);
    const double delta = mesh_.edge_delta_m(j);
    const double sponge = sponge_rate_per_s_[j];
    // Chezy friction coefficient on the bottom layer, velocity relative to
    // the bottom (frame velocity added back), m/s.
    double gamma = 0.0;
    if (chezy2 > 0) {
      const Eigen::Vector2d ub =
          0.5 * (cell_vectors[0][l] + cell_vectors[0][r]) + frame.velocity_old_m_s;
      gamma = g * std::hypot(ub.norm(), o.chezy_regularization_m_s) / chezy2;
      if (trace && pass == 0) {
        trace->bottom_velocity_m_s[j] = ub;
        trace->friction_gamma_m_s[j] = gamma;
      }
    }
    const double grad_old = g * (1 - theta) * dt / delta * (head[r] - head[l]);
    const double un_ext = u_ext.dot(n);
    const double accel_n = frame_accel.dot(n);
    int top = -1;
    for (int k = 0; k < nl; ++k) {
      sub[k] = sup[k] = 0.0;
      if (dz[k] > 0) top = k;
    }
    for (int k = 0; k < nl; ++k) {
      if (dz[k] <= 0) {
        dia[k] = 1.0;  // dry layer under the hull: u = 0
        rhs1[k] = rhs2[k] = 0.0;
        continue;
      }
      dia[k] = dz[k] * (1.0 + dt * sponge);
      rhs1[k] = dz[k];
      rhs2[k] = dz[k] * (fu_(k, j) - dt * accel_n + dt * sponge * un_ext) - grad_old * dz[k];
    }
    // Bottom friction acts on the velocity relative to the bottom,
    // u' + V = u' - u_ext (layer 0 is always wet).
    dia[0] += dt * gamma;
    rhs2[0] += dt * gamma * un_ext;
    if (o.vertical_viscosity_m2_s > 0) {
      for (int k = 0; k < top; ++k) {
        const double c = dt * o.vertical_viscosity_m2_s / (0.5 * (dz[k] + dz[k + 1]));
        dia[k] += c;
        dia[k + 1] += c;
        sup[k] = -c;
        sub[k + 1] = -c;
      }
    }
    SolveTridiagonal(nl, sub.data(), dia.data(), sup.data(), rhs1.data(), work.data());
    SolveTridiagonal(nl, sub.data(), dia.data(), sup.data(), rhs2.data(), work.data());
    double q = 0.0, r_flux = 0.0;
    for (int k = 0; k < nl; ++k) {
      ainv_dz_(k, j) = rhs1[k];
      ainv_g_(k, j) = rhs2[k];
      q += dz[k] * rhs1[k];
      r_flux += dz[k] * rhs2[k];
    }
    wave_operator_.AddEdgeCoupling(j, g * theta * theta * dt * dt * len / delta * q);
    const double flux = dt * len * (theta * r_flux + (1 - theta) * flux_old);
    problem.rhs_m3[l] -= flux;
    problem.rhs_m3[r] += flux;
  }

  // Sponge on the elevation: d eta / dt = ... - sigma (eta - eta_ext), implicit,
  // eta_ext = 0; the volume it removes is counted as boundary outflow.
  for (int i = 0; i < nc; ++i)
    if (elevation_sponge_ && sponge_cell_rate_per_s_[i] > 0)
      wave_operator_.AddDiagonal(i, dt * sponge_cell_rate_per_s_[i] * area_[i]);

  // 4. Constrained elevation solve (eqs. 12 and 14).
  if (!contact_->Solve(problem, &head_new, &eta_new, &lambda_new, &diag->contact)) {
    diag->message = "constraint solver: " + diag->contact.message;
    return false;
  }
  if (trace) {
    FlowStepTrace::Pass tp;
    tp.eta_depth_m = eta_depth;
    tp.dz_m = dz_;
    tp.ainv_dz = ainv_dz_;
    tp.ainv_g_m_s = ainv_g_;
    tp.head_m = head_new;
    trace->passes.push_back(std::move(tp));
  }
  contact_total.iterations += diag->contact.iterations;
  contact_total.linear_solves += diag->contact.linear_solves;
  contact_total.inner_iterations += diag->contact.inner_iterations;
  contact_total.triangular_solves += diag->contact.triangular_solves;
  contact_total.factorizations += diag->contact.factorizations;
  eta_depth_last = eta_depth;
  eta_depth = 0.5 * (state->eta_m + eta_new);
  }
  contact_total.converged = true;
  contact_total.residual_m3 = diag->contact.residual_m3;
  diag->contact = contact_total;

  // 5. Back-substitution for U^{n+1}; outflow through open boundaries.
  Eigen::MatrixXd u_new(nl, ne);
  double outflow = 0.0, max_courant = 0.0;
  for (int j = 0; j < ne; ++j) {
    const int l = mesh_.edge_cells(j)[0];
    const double len = mesh_.edge_length_m(j);
    if (mesh_.is_boundary_edge(j)) {
      if (OpenBoundaryRegime(j, u_ext) == OpenRegime::kWall) {
        u_new.col(j).setZero();
        continue;
      }
      const double un = BoundaryVelocity(j, u_ext, frame_accel, dt, c_flather * head_new[l]);
      double flux_new = 0.0, flux_old = 0.0;
      for (int k = 0; k < nl; ++k) {
        u_new(k, j) = dz_(k, j) > 0 ? un : 0.0;
        flux_new += dz_(k, j) * u_new(k, j);
        flux_old += dz_(k, j) * u(k, j);
      }
      outflow += dt * len * (theta * flux_new + (1 - theta) * flux_old);
      continue;
    }
    const int r = mesh_.edge_cells(j)[1];
    const double grad = g * theta * dt / mesh_.edge_delta_m(j) * (head_new[r] - head_new[l]);
    for (int k = 0; k < nl; ++k) {
      u_new(k, j) = ainv_g_(k, j) - grad * ainv_dz_(k, j);
      max_courant = std::max(max_courant, std::abs(u_new(k, j)) * dt / mesh_.edge_delta_m(j));
    }
  }

  for (int i = 0; i < nc; ++i)
    if (elevation_sponge_) outflow += dt * sponge_cell_rate_per_s_[i] * area_[i] * head_new[i];

  // 6. Vertical velocity: the correction step (eq. 10) with the hydrodynamic
  //    pressure, or, hydrostatic, from continuity with the theta-weighted
  //    velocity (so that the surface's w is d eta / dt), bottom (w = 0) up.
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(nl, nc);
  if (nonhydrostatic_) {
    Eigen::MatrixXd dz_cell(nl, nc), wbar(nl, nc), q;
    // The rigid lid makes the pressed cells' q_N unknowns; the splitting
    // leaves q_N = 0 everywhere (flow_options.h).
    const bool rigid_lid = o.nonhydrostatic_hull == "rigid_lid";
    std::vector<char> contact(nc, 0);
    for (int i = 0; i < nc; ++i) {
      LayerThickness(eta_depth_last[i], dz_cell.col(i).data());
      if (rigid_lid) contact[i] = lambda_new[i] > 0.0;
    }
    // wbar~: the layer means of w^n at the foot of the characteristic
    // through the centroid (the undisturbed exterior has w = 0), relaxed
    // toward 0 in the sponge like the horizontal momentum (implicit).
    if (trace) {
      trace->nonhydrostatic.foot_m.resize(static_cast<size_t>(nl) * nc);
      trace->nonhydrostatic.foot_cell.resize(static_cast<size_t>(nl) * nc);
    }
    std::vector<char> back_inside;  // per cell of a layer: its foot lies in omega
    for (int k = 0; k < nl; ++k) {
      Eigen::VectorXd wk(nc);
      for (int i = 0; i < nc; ++i)
        wk[i] = 0.5 * ((k > 0 ? state->w_m_s(k - 1, i) : 0.0) + state->w_m_s(k, i));
      const Eigen::VectorXd nodal = cell_sampler_.NodalValues(wk);
      const double defect_weight = o.SemiLagrangianDefectWeight();
      back_inside.assign(nc, 0);
      for (int i = 0; i < nc; ++i) {
        int hint = i;
        const Eigen::Vector2d foot = mesh_.cell_centroid(i) - dt * cell_vectors[k][i];
        const std::optional<double> sampled = cell_sampler_.Sample(nodal, foot, &hint);
        back_inside[i] = sampled.has_value();
        double w_foot = sampled.value_or(0.0);
        if (trace) {
          trace->nonhydrostatic.foot_m[k * nc + i] = foot;
          trace->nonhydrostatic.foot_cell[k * nc + i] = sampled ? hint : -1;
        }
        if (defect_weight > 0) {
          // The interpolant at the centroid: the mean of the cell's nodes.
          const auto& nd = mesh_.cell_nodes(i);
          w_foot += defect_weight * (wk[i] - (nodal[nd[0]] + nodal[nd[1]] + nodal[nd[2]]) / 3.0);
        }
        wbar(k, i) = w_foot;
      }
      // MacCormack's round trip (semi_lagrangian.h), on the same foot points
      // traced forward; cells whose foot left omega keep the sampled value.
      if (o.semi_lagrangian == "maccormack") {
        const Eigen::VectorXd hat = wbar.row(k).transpose();
        const Eigen::VectorXd nodal_hat = cell_sampler_.NodalValues(hat);
        if (trace) {
          if (k == 0) {
            trace->nonhydrostatic.forward_foot_m.assign(static_cast<size_t>(nl) * nc, Eigen::Vector2d::Zero());
            trace->nonhydrostatic.forward_foot_cell.assign(static_cast<size_t>(nl) * nc, -1);
            trace->nonhydrostatic.w_hat_m_s.resize(nl, nc);
          }
          trace->nonhydrostatic.w_hat_m_s.row(k) = hat.transpose();
        }
        for (int i = 0; i < nc; ++i) {
          if (!back_inside[i]) continue;
          int hint = i;
          const Eigen::Vector2d forward = mesh_.cell_centroid(i) + dt * cell_vectors[k][i];
          const std::optional<double> tilde = cell_sampler_.Sample(nodal_hat, forward, &hint);
          if (!tilde || semi_lagrangian_.TouchesOpenBoundary(hint)) continue;
          wbar(k, i) = hat[i] + 0.5 * (wk[i] - *tilde);
          if (trace) {
            trace->nonhydrostatic.forward_foot_m[k * nc + i] = forward;
            trace->nonhydrostatic.forward_foot_cell[k * nc + i] = hint;
          }
        }
      }
      for (int i = 0; i < nc; ++i) wbar(k, i) /= 1.0 + dt * sponge_cell_rate_per_s_[i];
    }
    NonHydrostaticCorrection::Input in;
    in.dt_s = dt;
    in.dz_edge_m = &dz_;
    in.dz_cell_m = &dz_cell;
    in.contact = &contact;
    in.hull_cells = hull && rigid_lid ? &hull->cells : nullptr;
    in.theta = theta;
    Eigen::VectorXd eta_change;
    if (!nonhydrostatic_->Apply(in, &u_new, &wbar, &q, &eta_change, &diag->nonhydrostatic, &w)) {
      diag->message = diag->nonhydrostatic.message;
      return false;
    }
    eta_new += eta_change;
    head_new += eta_change;
    outflow += diag->nonhydrostatic.boundary_outflow_m3;
    for (int i = 0; i < nc; ++i)
      if (lambda_new[i] > 0.0)
        diag->nonhydrostatic.max_hull_surface_rise_m =
            std::max(diag->nonhydrostatic.max_hull_surface_rise_m, eta_change[i]);
    if (trace) {
      trace->nonhydrostatic.dz_cell_m = dz_cell;
      trace->nonhydrostatic.q_m2_s2 = q;
      trace->nonhydrostatic.u_m_s = u_new;
    }
    state->q_m2_s2 = std::move(q);
    max_courant = 0.0;
    for (int j = 0; j < ne; ++j)
      if (!mesh_.is_boundary_edge(j))
        for (int k = 0; k < nl; ++k)
          max_courant = std::max(max_courant, std::abs(u_new(k, j)) * dt / mesh_.edge_delta_m(j));
  } else {
    for (int i = 0; i < nc; ++i) {
      double below = 0.0;
      for (int k = 0; k < nl; ++k) {
        double div = 0.0;
        for (int a = 0; a < 3; ++a) {
          const int j = mesh_.cell_edge(i, a);
          const double u_old =
              o.AdvectedExplicitFlux() && !mesh_.is_boundary_edge(j) ? fu_(k, j) : u(k, j);
          div += mesh_.cell_edge_sign(i, a) * mesh_.edge_length_m(j) * dz_(k, j) *
                 (theta * u_new(k, j) + (1 - theta) * u_old);
        }
        below -= div / area_[i];
        w(k, i) = below;
      }
    }
  }

  state->u_m_s = std::move(u_new);
  state->w_m_s = std::move(w);
  state->head_m = std::move(head_new);
  state->eta_m = std::move(eta_new);
  state->lambda_m2_s2 = std::move(lambda_new);
  state->time_s += dt;
  diag->boundary_outflow_m3 = outflow;
  diag->max_courant = max_courant;
  return true;
}

std::vector<Eigen::Vector2d> HydrostaticStep::DepthAveragedVelocity(const FlowState& s) const {
  const int nl = options_.num_layers;
  std::vector<Eigen::Vector2d> out(mesh_.num_cells(), Eigen::Vector2d::Zero());
  Eigen::VectorXd flux(mesh_.num_edges());
  std::vector<double> dz(nl);
  for (int j = 0; j < mesh_.num_edges(); ++j) {
    LayerThickness(EdgeSurface(s.eta_m, j), dz.data());
    double q = 0.0, d = 0.0;
    for (int k = 0; k < nl; ++k) {
      q += dz[k] * s.u_m_s(k, j);
      d += dz[k];
    }
    flux[j] = d > 0 ? q / d : 0.0;
  }
  reconstruction_.CellVectors(flux, &out);
  return out;
}

double HydrostaticStep::WaterEnergy_J(const FlowState& s, const Eigen::Vector2d& v_frame) const {
  const double rho = options_.density_kg_m3, g = options_.gravity_m_s2;
  double e = 0.5 * rho * g * area_.dot(s.eta_m.cwiseAbs2());
  const int nl = options_.num_layers;
  std::vector<double> dz(nl);
  for (int j = 0; j < mesh_.num_edges(); ++j) {
    LayerThickness(EdgeSurface(s.eta_m, j), dz.data());
    const double vn = v_frame.dot(mesh_.edge_normal(j));
    double ke = 0;
    for (int k = 0; k < nl; ++k) ke += dz[k] * std::pow(s.u_m_s(k, j) + vn, 2);
    e += 0.5 * rho * mesh_.edge_length_m(j) * mesh_.edge_delta_m(j) * ke;
  }
  return e;
}

HydrostaticStep::EnergySinks HydrostaticStep::WaterEnergySinks(const FlowState& s,
                                                               const Eigen::Vector2d& v_frame) const {
  const double rho = options_.density_kg_m3, g = options_.gravity_m_s2, h = options_.depth_m;
  const int nl = options_.num_layers;
  std::vector<double> dz(nl);
  EnergySinks out;
  for (int j = 0; j < mesh_.num_edges(); ++j) {
    const bool boundary = mesh_.is_boundary_edge(j);
    if (boundary && mesh_.edge_boundary_kind(j) == BoundaryKind::kWall) continue;
    if (!boundary && sponge_rate_per_s_[j] == 0) continue;
    LayerThickness(EdgeSurface(s.eta_m, j), dz.data());
    const double vn = v_frame.dot(mesh_.edge_normal(j));
    double q = 0, d = 0, ke = 0;
    for (int k = 0; k < nl; ++k) {
      q += dz[k] * s.u_m_s(k, j);
      d += dz[k];
      ke += dz[k] * std::pow(s.u_m_s(k, j) + vn, 2);
    }
    out.sponge_W += rho * sponge_rate_per_s_[j] * mesh_.edge_length_m(j) * mesh_.edge_delta_m(j) * ke;
    if (!boundary) continue;
    const double eta = s.eta_m[mesh_.edge_cells(j)[0]], un = d > 0 ? q / d : 0.0, uen = un + vn;
    out.boundary_W += mesh_.edge_length_m(j) *
                      (rho * g * (h + eta) * eta * uen +
                       (0.5 * rho * g * eta * eta + 0.5 * rho * (h + eta) * uen * uen) * un);
  }
  for (int i = 0; i < mesh_.num_cells(); ++i)
    if (elevation_sponge_) out.sponge_W += rho * g * sponge_cell_rate_per_s_[i] * area_[i] * s.eta_m[i] * s.head_m[i];
  return out;
}

double HydrostaticStep::WaterVolume_m3(const FlowState& s) const {
  return area_.dot((s.eta_m.array() + options_.depth_m).matrix());
}

}  // namespace rowflow
