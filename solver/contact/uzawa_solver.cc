#include "solver/contact/uzawa_solver.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace rowflow::internal {

UzawaSolver::UzawaSolver(const ContactSolverOptions& options, const Mesh& mesh)
    : options_(options), k_(mesh), factor_(k_) {}

bool UzawaSolver::Solve(const ElevationProblem& p, Eigen::VectorXd* head, Eigen::VectorXd* eta,
                        Eigen::VectorXd* lambda, ContactStepSummary* summary) {
  *summary = ContactStepSummary();
  if (p.body) {
    summary->message =
        "uzawa cannot solve the body's heave and pitch with the elevation (dynamics.coupling = "
        "\"implicit\"); use contact.solver = \"active_set\" or dynamics.coupling = \"explicit\"";
    return false;
  }
  if (p.hull && p.hull->samples_per_cell != 1) {
    summary->message = fmt::format(
        "uzawa needs one Psi sample per cell (hull.subgrid_refinement = 1), got {}",
        p.hull->samples_per_cell);
    return false;
  }
  const Eigen::VectorXd& a = *p.area_m2;
  const int n = static_cast<int>(a.size());
  k_.AssignValues(*p.wave_operator);
  for (int i = 0; i < n; ++i) k_.AddDiagonal(i, a[i]);
  if (!factor_.Factorize(k_)) {
    summary->message = "elevation matrix A + T is not positive definite";
    return false;
  }
  summary->factorizations = 1;
  const Eigen::SparseMatrix<double>& t = p.wave_operator->matrix();
  const double g = p.gravity_m_s2, rho = options_.uzawa_rho_m_s2;
  // Warm start: the previous step's multiplier, restricted to hull cells.
  Eigen::VectorXd lam = Eigen::VectorXd::Zero(n);
  if (p.hull)
    for (int i : p.hull->cells) lam[i] = std::max(0.0, (*lambda)[i]);
  Eigen::VectorXd e;
  // lambda^{k+1} on the hull cells (lambda is zero elsewhere).
  std::vector<double> lam_new(p.hull ? p.hull->cells.size() : 0);
  for (int it = 0; it < options_.max_uzawa_iterations; ++it) {
    factor_.Solve(p.rhs_m3 - t * (lam / g), &e);
    ++summary->linear_solves;
    ++summary->triangular_solves;
    ++summary->iterations;
    double change2 = 0.0;
    for (size_t s = 0; s < lam_new.size(); ++s) {
      const int i = p.hull->cells[s];
      lam_new[s] = std::max(0.0, lam[i] + rho * (e[i] - p.hull->psi_m[s]));
      change2 += a[i] * (lam_new[s] - lam[i]) * (lam_new[s] - lam[i]);
    }
    if (std::sqrt(change2) <= options_.uzawa_epsilon) {
      summary->converged = true;
      break;
    }
    if (it + 1 == options_.max_uzawa_iterations) break;  // keep the lambda e saw
    for (size_t s = 0; s < lam_new.size(); ++s) lam[p.hull->cells[s]] = lam_new[s];
  }
  *eta = e;
  *lambda = lam;
  *head = e + lam / g;
  // Residual of the constraint form: A eta + T H - b (the head form's W uses
  // min(H, Psi), which Uzawa meets only to its tolerance).
  summary->residual_m3 = (a.cwiseProduct(e) + t * *head - p.rhs_m3).cwiseAbs().maxCoeff();
  if (!summary->converged)
    summary->message = fmt::format("uzawa did not reach epsilon = {} in {} iterations",
                                   options_.uzawa_epsilon, options_.max_uzawa_iterations);
  return summary->converged;
}

}  // namespace rowflow::internal
