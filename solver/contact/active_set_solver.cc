#include "solver/contact/active_set_solver.h"

#include <algorithm>
#include <fmt/format.h>

#include <Eigen/LU>
#include <cmath>

namespace rowflow::internal {

ActiveSetSolver::ActiveSetSolver(const ContactSolverOptions& options, const Mesh& mesh)
    : options_(options), k_(mesh), k_ref_(mesh), factor_(k_ref_) {}

void ActiveSetSolver::NewtonDiagonal(const ElevationProblem& p, const Eigen::VectorXd& head,
                                     Eigen::VectorXd* diag, std::vector<int>* free_count) const {
  *diag = *p.area_m2;
  free_count->clear();
  if (!p.hull) return;
  const int q = p.hull->samples_per_cell;
  free_count->resize(p.hull->cells.size());
  for (size_t s = 0; s < p.hull->cells.size(); ++s) {
    const int i = p.hull->cells[s];
    const double* psi = &p.hull->psi_m[s * q];
    int n = 0;
    for (int k = 0; k < q; ++k) n += psi[k] > head[i];
    (*free_count)[s] = n;
    (*diag)[i] = (*p.area_m2)[i] * n / q;
  }
}

bool ActiveSetSolver::Refactorize(ContactStepSummary* summary) {
  k_ref_.AssignValues(k_);
  ++summary->factorizations;
  have_factor_ = factor_.Factorize(k_ref_);
  factor_is_current_ = have_factor_;
  if (!have_factor_) summary->message = "elevation matrix T + P is not positive definite";
  return have_factor_;
}

std::vector<double> ActiveSetSolver::CarriedState() const {
  if (!have_factor_) return {};
  const double* v = k_ref_.values();
  return {v, v + k_ref_.matrix().nonZeros()};
}

const SpdFactorization* ActiveSetSolver::KeptFactorOf(const DualGraphMatrix& k) const {
  if (!have_factor_ || k.matrix().nonZeros() != k_ref_.matrix().nonZeros()) return nullptr;
  const double *a = k.values(), *b = k_ref_.values();
  for (Eigen::Index i = 0; i < k.matrix().nonZeros(); ++i)
    if (a[i] != b[i]) return nullptr;
  return &factor_;
}

bool ActiveSetSolver::RestoreCarriedState(const std::vector<double>& values) {
  have_factor_ = factor_is_current_ = false;
  if (values.empty()) return true;
  if (static_cast<Eigen::Index>(values.size()) != k_ref_.matrix().nonZeros()) return false;
  std::copy(values.begin(), values.end(), k_ref_.values());
  have_factor_ = factor_.Factorize(k_ref_);
  return have_factor_;
}

bool ActiveSetSolver::SolveNewtonSystem(const Eigen::VectorXd& rhs, int pcg_budget,
                                        Eigen::VectorXd* x, ContactStepSummary* summary) {
  if (!have_factor_ && !Refactorize(summary)) return false;
  if (factor_is_current_) {
    // The factor is of K itself (refactorized within this Newton iteration):
    // a direct solve.
    factor_.Solve(rhs, x);
    ++summary->triangular_solves;
    return true;
  }
  // CG on K x = rhs preconditioned by the kept factor of K_ref (an earlier
  // step's or iteration's matrix). K differs from K_ref by the change of the
  // flux areas since then and the diagonal of cells whose contact changed,
  // so a few iterations suffice; when they do not, refactorize.
  const Eigen::SparseMatrix<double>& k = k_.matrix();
  const double rhs_norm = std::max(rhs.norm(), 1e-300);
  const double tol = options_.pcg_relative_tolerance * rhs_norm;
  Eigen::VectorXd r = rhs - k * *x, z, d, kd;
  int it = 0;
  if (r.norm() > tol) {
    factor_.Solve(r, &z);
    ++summary->triangular_solves;
    d = z;
    double rz = r.dot(z);
    while (it < pcg_budget) {
      kd = k * d;
      const double alpha = rz / d.dot(kd);
      *x += alpha * d;
      r -= alpha * kd;
      ++it;
      if (r.norm() <= tol) break;
      factor_.Solve(r, &z);
      ++summary->triangular_solves;
      const double rz_new = r.dot(z);
      d = z + (rz_new / rz) * d;
      rz = rz_new;
    }
  }
  summary->inner_iterations += it;
  // Accept on the true residual (the recurrence can drift from it).
  if (r.norm() <= tol && (rhs - k * *x).norm() <= 10 * tol) return true;
  // Slow convergence: the kept factor is too far from K. Start afresh.
  if (!Refactorize(summary)) return false;
  factor_.Solve(rhs, x);
  ++summary->triangular_solves;
  return true;
}

namespace {
// The body's equations at (H, delta) (contact/body_coupling.h) and the
// Psi samples moved by delta.
// psi = psi0 + S (delta - delta_lin).
void MovePsi(const BodyCoupling& b, const std::vector<double>& psi0, const Eigen::VectorXd& delta,
             const Eigen::VectorXd& delta_lin, std::vector<double>* psi) {
  const int m = b.num_dofs;
  for (size_t q = 0; q < psi0.size(); ++q) {
    double v = psi0[q];
    for (int j = 0; j < m; ++j) v += b.psi_sensitivity[q * m + j] * (delta[j] - delta_lin[j]);
    (*psi)[q] = v;
  }
}

// Contact status of every sample (Psi_q < H_i), HullSamples order.
void PressedSamples(const HullSamples& hull, const Eigen::VectorXd& head,
                    std::vector<char>* pressed) {
  const int q = hull.samples_per_cell;
  pressed->resize(hull.psi_m.size());
  for (size_t s = 0; s < hull.cells.size(); ++s)
    for (int k = 0; k < q; ++k) (*pressed)[s * q + k] = hull.psi_m[s * q + k] < head[hull.cells[s]];
}
}  // namespace

bool ActiveSetSolver::Solve(const ElevationProblem& p_in, Eigen::VectorXd* head,
                            Eigen::VectorXd* eta, Eigen::VectorXd* lambda,
                            ContactStepSummary* summary) {
  *summary = ContactStepSummary();
  const int n = static_cast<int>(p_in.rhs_m3.size());
  // With a body, Psi moves with delta: the iteration works on a copy of the
  // samples whose psi_m follows the current delta.
  BodyCoupling* body = p_in.hull ? p_in.body : nullptr;
  ElevationProblem p = p_in;
  HullSamples moved;
  const int m = body ? body->num_dofs : 0;
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(m), delta_lin = Eigen::VectorXd::Zero(m);
  // Psi at the point of linearization (the predicted pose displaced by
  // delta_lin).
  std::vector<double> psi_lin;
  if (body) {
    moved = *p_in.hull;
    p.hull = &moved;
    psi_lin = p_in.hull->psi_m;
    body->relinearizations = 0;
  }
  Eigen::VectorXd h = *head;
  Eigen::VectorXd diag, w, rhs, h_new;
  std::vector<int> free_k, free_new;
  NewtonDiagonal(p, h, &diag, &free_k);
  // With a body: dR_H/d delta (n x m), K^-1 of it, d R_b / dH (m x n), and
  // the status of each sample.
  Eigen::MatrixXd c_cols, y_cols, e_rows;
  std::vector<char> pressed_k, pressed_new;
  if (body) PressedSamples(moved, h, &pressed_k);

  // A Newton matrix serves 1 + m solves (the head and, with a body, its m
  // columns); one refactorization, about max_pcg_iterations PCG iterations'
  // worth of work, is shared by all of them, so PCG gets its share of that.
  const int pcg_budget = std::max(1, options_.max_pcg_iterations / (1 + (body ? body->num_dofs : 0)));
  for (int it = 0; it < options_.max_newton_iterations; ++it) {
    EvaluateVolumeAboveDatum(p, h, &w);
    rhs = p.rhs_m3 - w + diag.cwiseProduct(h);
    k_.AssignValues(*p.wave_operator);
    for (int i = 0; i < n; ++i) k_.AddDiagonal(i, diag[i]);
    factor_is_current_ = false;
    h_new = h;
    if (!SolveNewtonSystem(rhs, pcg_budget, &h_new, summary)) return false;
    ++summary->linear_solves;
    ++summary->iterations;
    if (body) {
      // Newton for (H, delta): K H_new = rhs - C d_delta, body rows
      // E dH + D d_delta = -R_b; eliminate H by Y = K^-1 C.
      const int q = moved.samples_per_cell;
      c_cols.setZero(n, m);
      e_rows.setZero(m, n);
      Eigen::MatrixXd d = body->jacobian;
      Eigen::VectorXd r_b = body->jacobian * (delta - delta_lin) + body->residual0;
      for (size_t s = 0; s < moved.cells.size(); ++s) {
        const int i = moved.cells[s];
        const double wq = (*p.area_m2)[i] / q;
        for (int k = 0; k < q; ++k) {
          const size_t idx = s * q + k;
          const double depth = h[i] - moved.psi_m[idx];
          if (depth <= 0) continue;
          const double* sens = &body->psi_sensitivity[idx * m];
          const double* arm = &body->force_arm[idx * m];
          for (int j = 0; j < m; ++j) {
            c_cols(i, j) += wq * sens[j];
            e_rows(j, i) -= body->pressure_scale * wq * arm[j];
            r_b[j] -= body->pressure_scale * wq * depth * arm[j];
            for (int l = 0; l < m; ++l) d(j, l) += body->pressure_scale * wq * arm[j] * sens[l];
          }
        }
      }
      y_cols.resize(n, m);
      for (int j = 0; j < m; ++j) {
        Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
        if (c_cols.col(j).squaredNorm() > 0 &&
            !SolveNewtonSystem(c_cols.col(j), pcg_budget, &y, summary))
          return false;
        y_cols.col(j) = y;
      }
      const Eigen::MatrixXd schur = d - e_rows * y_cols;
      const Eigen::VectorXd d_delta =
          schur.fullPivLu().solve(-r_b - e_rows * (h_new - h));
      h_new -= y_cols * d_delta;
      delta += d_delta;
      MovePsi(*body, psi_lin, delta, delta_lin, &moved.psi_m);
    }
    NewtonDiagonal(p, h_new, &diag, &free_new);
    h = h_new;
    // Unchanged status of every sample between H^k and H^{k+1}: exact. The
    // free samples of a cell are those with Psi_q > H_i, so without a body
    // equal counts mean equal sets; with one the samples of a cell move by
    // different amounts under pitch, so the status of each sample is compared.
    bool same;
    if (body) {
      PressedSamples(moved, h, &pressed_new);
      same = pressed_new == pressed_k;
      pressed_k.swap(pressed_new);
    } else {
      same = free_new == free_k;
    }
    free_k = free_new;
    if (!same) continue;
    // Settled for this linearization: renew it about delta unless delta has
    // stopped moving away from the point of linearization.
    if (body && body->relinearize &&
        (delta - delta_lin).lpNorm<Eigen::Infinity>() > body->relinearize_tolerance) {
      if (body->relinearizations >= body->max_relinearizations) {
        summary->message = fmt::format(
            "the coupled hull and body did not converge in {} relinearizations (last change "
            "{:.3g})",
            body->max_relinearizations, (delta - delta_lin).lpNorm<Eigen::Infinity>());
        return false;
      }
      body->relinearize(delta, &psi_lin, body);
      ++body->relinearizations;
      delta_lin = delta;
      moved.psi_m = psi_lin;
      PressedSamples(moved, h, &pressed_k);
      NewtonDiagonal(p, h, &diag, &free_k);
      continue;
    }
    summary->converged = true;
    break;
  }
  *head = h;
  EtaLambdaFromHead(p, h, eta, lambda);
  summary->residual_m3 = HeadFormResidual(p, h);
  if (body) body->delta = delta;
  if (!summary->converged)
    summary->message = fmt::format("active set did not settle in {} iterations",
                                   options_.max_newton_iterations);
  return summary->converged;
}

}  // namespace rowflow::internal
