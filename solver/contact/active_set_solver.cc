#include "solver/contact/active_set_solver.h"

#include <fmt/format.h>

#include <cmath>

namespace rowflow::internal {

ActiveSetSolver::ActiveSetSolver(const ContactSolverOptions& options, const Mesh& mesh)
    : options_(options), k0_(mesh), factor_(k0_) {}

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

bool ActiveSetSolver::Solve(const ElevationProblem& p, Eigen::VectorXd* head,
                            Eigen::VectorXd* eta, Eigen::VectorXd* lambda,
                            ContactStepSummary* summary) {
  *summary = ContactStepSummary();
  const int n = static_cast<int>(p.rhs_m3.size());
  Eigen::VectorXd h = *head;
  Eigen::VectorXd diag0, diag, w, rhs, h_new;
  std::vector<int> free0, free_k, free_new;

  NewtonDiagonal(p, h, &diag0, &free0);
  k0_.AssignValues(*p.wave_operator);
  for (int i = 0; i < n; ++i) k0_.AddDiagonal(i, diag0[i]);
  if (!factor_.Factorize(k0_)) {
    summary->message = "elevation matrix T + P is not positive definite (all cells covered?)";
    return false;
  }
  summary->factorizations = 1;
  diag = diag0;
  free_k = free0;

  for (int it = 0; it < options_.max_newton_iterations; ++it) {
    EvaluateVolumeAboveDatum(p, h, &w);
    rhs = p.rhs_m3 - w + diag.cwiseProduct(h);
    // Cells whose diagonal differs from the factorized one.
    int changed = 0;
    for (int i = 0; i < n; ++i) changed += diag[i] != diag0[i];
    if (changed > options_.max_pcg_rank) {
      // Too many changes for a cheap correction: refactorize T + P_k.
      k0_.AssignValues(*p.wave_operator);
      for (int i = 0; i < n; ++i) k0_.AddDiagonal(i, diag[i]);
      if (!factor_.Factorize(k0_)) {
        summary->message = "elevation matrix T + P is not positive definite";
        return false;
      }
      ++summary->factorizations;
      diag0 = diag;
      changed = 0;
    }
    if (changed == 0) {
      factor_.Solve(rhs, &h_new);
      ++summary->triangular_solves;
    } else {
      // CG on (T + P_k) x = rhs, preconditioned by the factor of T + P_0:
      // converges in about changed + 1 iterations.
      const Eigen::VectorXd ddiff = diag - diag0;
      auto apply = [&](const Eigen::VectorXd& x) -> Eigen::VectorXd {
        return k0_.matrix() * x + ddiff.cwiseProduct(x);
      };
      h_new = h;
      Eigen::VectorXd r = rhs - apply(h_new), z, pdir, ap;
      const double rhs_norm = std::max(rhs.norm(), 1e-300);
      factor_.Solve(r, &z);
      pdir = z;
      double rz = r.dot(z);
      int k = 0;
      while (r.norm() > options_.pcg_relative_tolerance * rhs_norm &&
             k < options_.max_pcg_iterations) {
        ap = apply(pdir);
        const double alpha = rz / pdir.dot(ap);
        h_new += alpha * pdir;
        r -= alpha * ap;
        factor_.Solve(r, &z);
        const double rz_new = r.dot(z);
        pdir = z + (rz_new / rz) * pdir;
        rz = rz_new;
        ++k;
      }
      summary->inner_iterations += k;
      summary->triangular_solves += k + 1;
    }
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
