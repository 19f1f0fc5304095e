// The hydrostatic elevation step with the hull as a unilateral constraint
// (paper eqs. 11-14 with constraint 12), in head form. With H = eta +
// lambda / g (lambda: hull pressure over density, m^2/s^2) the step is one
// piecewise-linear system
//
//   W_i(H_i) + (T H)_i = b_i,   W_i(H) = A_i mean_q min(H, Psi_iq)   (hull cells)
//                               W_i(H) = A_i H                        (others)
//
// with T the symmetric positive semidefinite wave operator of eq. (14)
// (an M-matrix on the dual graph, radiation terms on its diagonal). Then
// eta_i = W_i(H_i) / A_i <= Psi, lambda_i = g (H_i - eta_i) >= 0 and
// lambda (eta - Psi) = 0 sample by sample.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "solver/contact/body_coupling.h"
#include "solver/contact/hull_samples.h"
#include "solver/linalg/dual_graph_matrix.h"
#include "solver/mesh/mesh.h"

namespace rowflow {

struct ElevationProblem {
  const DualGraphMatrix* wave_operator = nullptr;  // T, m^2 (volume per metre of head)
  const Eigen::VectorXd* area_m2 = nullptr;        // A_i, one per cell
  const HullSamples* hull = nullptr;               // Psi samples at t^{n+1}
  Eigen::VectorXd rhs_m3;                          // b_i, one per cell
  double gravity_m_s2 = 9.81;                      // lambda = g (H - eta)
  // Optional: body degrees of freedom solved with H (contact/body_coupling.h;
  // active_set only). On return its delta is set and eta, lambda are those of
  // Psi(delta).
  BodyCoupling* body = nullptr;
};

// Per-step record of a constraint solve.
struct ContactStepSummary {
  bool converged = false;
  int iterations = 0;         // outer iterations (Newton or Uzawa)
  int linear_solves = 0;      // linear systems solved to full precision
                              // (one per Newton or Uzawa iteration)
  int triangular_solves = 0;  // forward/back substitutions with a factor
                              // (the unit of cost once factorized)
  int inner_iterations = 0;   // PCG iterations inside active-set corrections
  int factorizations = 0;     // numeric factorizations
  double residual_m3 = 0.0;   // max_i |W_i(H) + (T H)_i - b_i| at the end
  std::string message;
};

struct ContactSolverOptions {
  // "active_set": semismooth Newton on the head form (Brugnano-Casulli /
  //   Hintermueller-Ito-Kunisch), finite termination; any subgrid Q.
  // "uzawa": the paper's section 2.2 algorithm; needs Q = 1.
  std::string type = "active_set";
  // active_set: cap on Newton iterations (finite termination is typically
  // 2-5); CG tolerance (relative residual) of each Newton system, which
  // bounds the volume error per step to about that times the volume
  // change; CG iterations before the kept factor is renewed.
  int max_newton_iterations = 50;
  double pcg_relative_tolerance = 1e-13;
  int max_pcg_iterations = 12;
  // uzawa: step rho, m/s^2 (converges for 0 < rho < 2 g), stopping test
  // ||lambda^{k+1} - lambda^k||_{L2(omega)} <= epsilon (m^3/s^2), and cap.
  double uzawa_rho_m_s2 = 9.81;
  double uzawa_epsilon = 1e-9;
  int max_uzawa_iterations = 5000;

  bool IsValid(std::string* error) const;
};

class ConstrainedElevationSolver {
 public:
  virtual ~ConstrainedElevationSolver() = default;
  static std::unique_ptr<ConstrainedElevationSolver> Create(const ContactSolverOptions& options,
                                                            const Mesh& mesh);
  // In: head, eta, lambda at t^n (warm start). Out: at t^{n+1}. Returns
  // summary->converged; never aborts.
  virtual bool Solve(const ElevationProblem& problem, Eigen::VectorXd* head_m,
                     Eigen::VectorXd* eta_m, Eigen::VectorXd* lambda_m2_s2,
                     ContactStepSummary* summary) = 0;
  // What the solver carries from step to step besides the flow state (the
  // active set's preconditioner: the values of the matrix it last
  // factorized), so that a checkpoint restart continues bit for bit; empty
  // when it carries nothing. Restore refactorizes from those values (an
  // empty vector: start without a factor); false if they do not fit.
  virtual std::vector<double> CarriedState() const { return {}; }
  // The kept Cholesky factor when it is a factor of exactly `k` (same
  // values), else null: the gradients' linearization of the step just taken
  // (adjoint/flow_step_linearization.h) borrows it instead of factorizing
  // the same Newton matrix again. Valid until the solver's next solve
  // (SpdFactorization::num_factorizations tells).
  virtual const SpdFactorization* KeptFactorOf(const DualGraphMatrix& k) const {
    (void)k;
    return nullptr;
  }
  virtual bool RestoreCarriedState(const std::vector<double>& values) { return values.empty(); }
};

// W(H) and the residual of the head form, shared by both solvers and tests.
void EvaluateVolumeAboveDatum(const ElevationProblem& problem, const Eigen::VectorXd& head_m,
                              Eigen::VectorXd* w_m3);
double HeadFormResidual(const ElevationProblem& problem, const Eigen::VectorXd& head_m);
// eta = W(H) / A and lambda = g (H - eta) from a head field.
void EtaLambdaFromHead(const ElevationProblem& problem, const Eigen::VectorXd& head_m,
                       Eigen::VectorXd* eta_m, Eigen::VectorXd* lambda_m2_s2);

}  // namespace rowflow
