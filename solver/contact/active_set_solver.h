// Semismooth Newton for W(H) + T H = b (see constrained_elevation_solver.h).
// Each iteration solves (T + P_k) H^{k+1} = b - W(H^k) + P_k H^k with
// P_k = diag(dW/dH at H^k) (area times the fraction of free samples). The
// iteration stops when no Psi sample changes status between H^k and H^{k+1}:
// W is then linear between them and H^{k+1} solves the piecewise-linear
// system exactly (Brugnano & Casulli 2008: finite, monotone termination
// because -W(-y) is convex and T + P an M-matrix; in the Q = 1 case this is
// the primal-dual active set method of Hintermueller, Ito & Kunisch 2002).
//
// Cost: the Newton systems are solved by CG preconditioned with a kept
// Cholesky factor of an earlier Newton matrix (of this step or an earlier
// one). Between steps the matrix changes only through the flux areas (eta
// moves by millimetres against metres of depth) and, between iterations,
// on the diagonal of cells whose contact changed, so CG converges in a few
// iterations; when it needs more than max_pcg_iterations / (1 + m) (m body
// unknowns: each Newton matrix then serves 1 + m solves, which share one
// refactorization) the matrix is refactorized (numeric only: the pattern
// was analysed once) and the remaining solves with it are direct. The summary
// counts factorizations, triangular solves and CG iterations.
#pragma once

#include "solver/contact/constrained_elevation_solver.h"

namespace rowflow::internal {

class ActiveSetSolver final : public ConstrainedElevationSolver {
 public:
  ActiveSetSolver(const ContactSolverOptions& options, const Mesh& mesh);
  bool Solve(const ElevationProblem& problem, Eigen::VectorXd* head_m, Eigen::VectorXd* eta_m,
             Eigen::VectorXd* lambda_m2_s2, ContactStepSummary* summary) override;
  std::vector<double> CarriedState() const override;
  bool RestoreCarriedState(const std::vector<double>& values) override;
  const SpdFactorization* KeptFactorOf(const DualGraphMatrix& k) const override;

 private:
  // Diagonal dW/dH at `head`, and the number of free samples per hull slot.
  void NewtonDiagonal(const ElevationProblem& p, const Eigen::VectorXd& head,
                      Eigen::VectorXd* diag, std::vector<int>* free_count) const;

  // Factorizes K_ref = K (the current Newton matrix).
  bool Refactorize(ContactStepSummary* summary);
  // Solves K x = rhs (x: in, the initial guess; out, the solution), by PCG
  // with the kept factor for at most pcg_budget iterations, else afresh.
  bool SolveNewtonSystem(const Eigen::VectorXd& rhs, int pcg_budget, Eigen::VectorXd* x,
                         ContactStepSummary* summary);

  ContactSolverOptions options_;
  DualGraphMatrix k_;       // current Newton matrix T + P_k
  DualGraphMatrix k_ref_;   // the matrix whose factor is kept
  SpdFactorization factor_; // Cholesky factor of k_ref_, kept across steps
  bool have_factor_ = false;
  bool factor_is_current_ = false;  // k_ref_ == k_ (no K change since Refactorize)
};

}  // namespace rowflow::internal
