#include "optimize/optimizer_options.h"

#include <fmt/format.h>
#include <nlopt.h>

#include <cmath>

namespace rowflow::optimize {

bool OptimizerOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (library != "nlopt" && library != "ipopt")
    return fail(fmt::format("algorithm.library = \"{}\": allowed \"nlopt\", \"ipopt\"", library));
  if (library == "ipopt" && algorithm != "ipopt")
    return fail(fmt::format("algorithm.name = \"{}\" with library ipopt: allowed \"ipopt\"", algorithm));
  if (library == "nlopt" && nlopt_algorithm_from_string(algorithm.c_str()) < 0)
    return fail(fmt::format(
        "algorithm.name = \"{}\": not an NLopt algorithm (e.g. LD_SLSQP, LD_MMA, LD_LBFGS, "
        "LN_BOBYQA, LN_COBYLA, GN_ISRES)",
        algorithm));
  if (!(xtol_rel >= 0 && xtol_rel < 1)) return fail(fmt::format("algorithm.xtol_rel = {}: allowed [0, 1)", xtol_rel));
  if (!(ftol_rel >= 0 && ftol_rel < 1)) return fail(fmt::format("algorithm.ftol_rel = {}: allowed [0, 1)", ftol_rel));
  if (max_evaluations < 1 || max_evaluations > 1000000)
    return fail(fmt::format("algorithm.max_evaluations = {}: allowed 1 to 1000000", max_evaluations));
  if (!(max_time_s >= 0)) return fail(fmt::format("algorithm.max_time_s = {}: allowed >= 0", max_time_s));
  if (!(tol > 0 && tol < 1)) return fail(fmt::format("algorithm.tol = {}: allowed (0, 1)", tol));
  if (!(constraint_tol > 0)) return fail(fmt::format("algorithm.constraint_tol = {}: allowed > 0", constraint_tol));
  if (!(objective_scale >= 0) || !std::isfinite(objective_scale))
    return fail(fmt::format("algorithm.objective_scale = {}: allowed >= 0 (0: |J(x0)|)", objective_scale));
  if (multistart < 1 || multistart > 10000)
    return fail(fmt::format("algorithm.multistart = {}: allowed 1 to 10000", multistart));
  if (population < 0) return fail(fmt::format("algorithm.population = {}: allowed >= 0", population));
  return true;
}

}  // namespace rowflow::optimize
