#include "solver/contact/active_set_solver.h"

#include <fmt/format.h>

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
  if (!have_factor_) summary->message = "elevation matrix T + P is not positive definite";
  return have_factor_;
}

bool ActiveSetSolver::SolveNewtonSystem(const Eigen::VectorXd& rhs, Eigen::VectorXd* x,
                                        ContactStepSummary* summary) {
  if (!have_factor_ && !Refactorize(summary)) return false;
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
    while (it < options_.max_pcg_iterations) {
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

bool ActiveSetSolver::Solve(const ElevationProblem& p, Eigen::VectorXd* head,
                            Eigen::VectorXd* eta, Eigen::VectorXd* lambda,
                            ContactStepSummary* summary) {
  *summary = ContactStepSummary();
  const int n = static_cast<int>(p.rhs_m3.size());
  Eigen::VectorXd h = *head;
  Eigen::VectorXd diag, w, rhs, h_new;
  std::vector<int> free_k, free_new;
  NewtonDiagonal(p, h, &diag, &free_k);

  for (int it = 0; it < options_.max_newton_iterations; ++it) {
    EvaluateVolumeAboveDatum(p, h, &w);
    rhs = p.rhs_m3 - w + diag.cwiseProduct(h);
    k_.AssignValues(*p.wave_operator);
    for (int i = 0; i < n; ++i) k_.AddDiagonal(i, diag[i]);
    h_new = h;
    if (!SolveNewtonSystem(rhs, &h_new, summary)) return false;
    ++summary->linear_solves;
    ++summary->iterations;
    NewtonDiagonal(p, h_new, &diag, &free_new);
    h = h_new;
    // Unchanged status of every sample between H^k and H^{k+1}: exact. The
    // free samples of a cell are those with Psi_q > H_i, so equal counts
    // mean equal sets.
    const bool same = free_new == free_k;
    free_k = free_new;
    if (same) {
      summary->converged = true;
      break;
    }
  }
  *head = h;
  EtaLambdaFromHead(p, h, eta, lambda);
  summary->residual_m3 = HeadFormResidual(p, h);
  if (!summary->converged)
    summary->message = fmt::format("active set did not settle in {} iterations",
                                   options_.max_newton_iterations);
  return summary->converged;
}

}  // namespace rowflow::internal
