// The paper's Uzawa algorithm (section 2.2) on the head form: with
// K = diag(A) + T factorized once per step,
//   solve K eta^{k+1} = b - T lambda^k / g,
//   lambda^{k+1} = max(lambda^k + rho (eta^{k+1} - Psi), 0),
// until ||lambda^{k+1} - lambda^k||_{L2(omega)} <= epsilon. The returned
// state is the last solve's (eta^{k+1}, lambda^k), so that H = eta + lambda/g
// is exactly the head the fluxes saw (volume is conserved whatever epsilon).
// Needs one Psi sample per cell (Q = 1).
#pragma once

#include "solver/contact/constrained_elevation_solver.h"

namespace rowflow::internal {

class UzawaSolver final : public ConstrainedElevationSolver {
 public:
  UzawaSolver(const ContactSolverOptions& options, const Mesh& mesh);
  bool Solve(const ElevationProblem& problem, Eigen::VectorXd* head_m, Eigen::VectorXd* eta_m,
             Eigen::VectorXd* lambda_m2_s2, ContactStepSummary* summary) override;

 private:
  ContactSolverOptions options_;
  DualGraphMatrix k_;
  SpdFactorization factor_;
};

}  // namespace rowflow::internal
