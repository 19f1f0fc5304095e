// Semismooth Newton for W(H) + T H = b (see constrained_elevation_solver.h).
// Each iteration solves (T + P_k) H^{k+1} = b - W(H^k) + P_k H^k with
// P_k = diag(dW/dH at H^k) (area times the fraction of free samples). The
// iteration stops when no Psi sample changes status between H^k and H^{k+1}:
// W is then linear between them and H^{k+1} solves the piecewise-linear
// system exactly (Brugnano & Casulli 2008: finite, monotone termination
// because -W(-y) is convex and T + P an M-matrix; in the Q = 1 case this is
// the primal-dual active set method of Hintermueller, Ito & Kunisch 2002).
//
// Cost: one numeric factorization per step (of T + P_0 at the warm start);
// later iterations differ from it only on the diagonal of cells whose
// samples changed status, so they are solved by CG preconditioned with that
// factor, which converges in about (number of changed cells + 1) iterations;
// past max_pcg_rank changed cells the matrix is refactorized instead.
#pragma once

#include "solver/contact/constrained_elevation_solver.h"

namespace rowflow::internal {

class ActiveSetSolver final : public ConstrainedElevationSolver {
 public:
  ActiveSetSolver(const ContactSolverOptions& options, const Mesh& mesh);
  bool Solve(const ElevationProblem& problem, Eigen::VectorXd* head_m, Eigen::VectorXd* eta_m,
             Eigen::VectorXd* lambda_m2_s2, ContactStepSummary* summary) override;

 private:
  // Diagonal dW/dH at `head`, and the number of free samples per hull slot.
  void NewtonDiagonal(const ElevationProblem& p, const Eigen::VectorXd& head,
                      Eigen::VectorXd* diag, std::vector<int>* free_count) const;

  ContactSolverOptions options_;
  DualGraphMatrix k0_;        // T + P_0, factorized once per step
  SpdFactorization factor_;
};

}  // namespace rowflow::internal
