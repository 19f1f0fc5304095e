#include "solver/contact/constrained_elevation_solver.h"

#include <fmt/format.h>

#include <stdexcept>

#include "solver/contact/active_set_solver.h"
#include "solver/contact/uzawa_solver.h"

namespace rowflow {

bool ContactSolverOptions::IsValid(std::string* error) const {
  if (type != "active_set" && type != "uzawa") {
    *error = fmt::format("contact.solver = \"{}\" is not one of \"active_set\", \"uzawa\"", type);
    return false;
  }
  if (max_newton_iterations < 1 || max_newton_iterations > 1000) {
    *error = fmt::format("contact.max_newton_iterations = {} must be in [1, 1000]",
                         max_newton_iterations);
    return false;
  }
  if (!(pcg_relative_tolerance > 0 && pcg_relative_tolerance < 1e-6)) {
    *error = fmt::format("contact.pcg_relative_tolerance = {} must be in (0, 1e-6)",
                         pcg_relative_tolerance);
    return false;
  }
  if (max_pcg_iterations < 0 || max_pcg_iterations > 1000) {
    *error = fmt::format("contact.max_pcg_iterations = {} must be in [0, 1000]", max_pcg_iterations);
    return false;
  }
  if (!(uzawa_rho_m_s2 > 0 && uzawa_rho_m_s2 < 2 * 9.81 * 1.0001)) {
    *error = fmt::format("contact.uzawa_rho_m_s2 = {} must be in (0, 2 g = 19.62)", uzawa_rho_m_s2);
    return false;
  }
  if (!(uzawa_epsilon > 0)) {
    *error = fmt::format("contact.uzawa_epsilon = {} must be > 0", uzawa_epsilon);
    return false;
  }
  if (max_uzawa_iterations < 1 || max_uzawa_iterations > 1000000) {
    *error = fmt::format("contact.max_uzawa_iterations = {} must be in [1, 1000000]",
                         max_uzawa_iterations);
    return false;
  }
  return true;
}

std::unique_ptr<ConstrainedElevationSolver> ConstrainedElevationSolver::Create(
    const ContactSolverOptions& options, const Mesh& mesh) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument(error);
  if (options.type == "uzawa") return std::make_unique<internal::UzawaSolver>(options, mesh);
  return std::make_unique<internal::ActiveSetSolver>(options, mesh);
}

void EvaluateVolumeAboveDatum(const ElevationProblem& p, const Eigen::VectorXd& h,
                              Eigen::VectorXd* w) {
  const Eigen::VectorXd& a = *p.area_m2;
  *w = a.cwiseProduct(h);
  if (!p.hull) return;
  for (size_t s = 0; s < p.hull->cells.size(); ++s) {
    const int i = p.hull->cells[s];
    (*w)[i] = a[i] * p.hull->MeanSurface(static_cast<int>(s), h[i]);
  }
}

double HeadFormResidual(const ElevationProblem& p, const Eigen::VectorXd& h) {
  Eigen::VectorXd w;
  EvaluateVolumeAboveDatum(p, h, &w);
  return (w + p.wave_operator->matrix() * h - p.rhs_m3).cwiseAbs().maxCoeff();
}

void EtaLambdaFromHead(const ElevationProblem& p, const Eigen::VectorXd& h, Eigen::VectorXd* eta,
                       Eigen::VectorXd* lambda) {
  *eta = h;
  lambda->setZero(h.size());
  if (!p.hull) return;
  for (size_t s = 0; s < p.hull->cells.size(); ++s) {
    const int i = p.hull->cells[s];
    (*eta)[i] = p.hull->MeanSurface(static_cast<int>(s), h[i]);
    (*lambda)[i] = p.gravity_m_s2 * (h[i] - (*eta)[i]);
  }
}

}  // namespace rowflow
