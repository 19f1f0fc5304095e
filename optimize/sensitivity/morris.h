// Morris elementary-effects screening on the unit hypercube [0,1]^k: r
// one-at-a-time trajectories on a p-level grid, and per parameter the mean
// mu, the mean absolute value mu* and the standard deviation sigma of its
// elementary effects. mu* ranks the parameters (a large mu*: the output
// moves with the parameter somewhere in the box); sigma > 0 says the
// effect depends on where it is taken (a nonlinearity or an interaction).
// The cost is r (k + 1) evaluations: a screening before the N (k + 2) of a
// Sobol' analysis (optimize/sensitivity/saltelli.h) on the survivors.
//
// Morris (1991), Factorial sampling plans for preliminary computational
// experiments, Technometrics 33, 161-174. Campolongo, Cariboni, Saltelli
// (2007), An effective screening design for sensitivity analysis of large
// models, Environ. Model. Softw. 22, 1509-1518 (mu*).
//
// Determinism: the design is a function of (k, options) alone, the same
// bits on every platform (std::mt19937_64 with integer draws written here,
// not the library's distributions). Ownership: value types.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace rowflow::sensitivity {

struct MorrisOptions {
  // r: trajectories, each k + 1 points; each parameter gets r elementary
  // effects. 10 to 50 is usual; mu*'s ranking settles well before sigma.
  int trajectories = 10;  // >= 2
  // p: grid levels {0, 1/(p-1), ..., 1} in each coordinate; the step is
  // Delta = p / (2 (p - 1)) (2/3 for p = 4), so that every level is
  // visited with equal probability.
  int levels = 4;  // even, >= 2
  uint64_t seed = 1;

  // False with a message naming the field, its value and the allowed range.
  bool IsValid(std::string* error) const;
};

// r trajectories of k + 1 points. Trajectory t's point s + 1 is its point s
// with one coordinate, step_parameter[t k + s], moved by
// step_delta[t k + s] = +-Delta; along a trajectory every coordinate moves
// exactly once.
//
// Construction (Morris 1991; Saltelli et al. 2008, Global Sensitivity
// Analysis: The Primer, section 3.3): B* = (1 x* + Delta/2 ((2B - J) D* +
// J)) P*, B the (k+1) x k strictly lower triangular matrix of ones, J the
// matrix of ones. Here, per trajectory and in this order of draws from
// std::mt19937_64(seed): the base point x*, each coordinate a level
// uniform among the lower p/2 ({0, ..., p/2 - 1} / (p - 1), so that x* +
// Delta <= 1); the signs D*, one per coordinate; the order P* in which the
// coordinates move (a Fisher-Yates shuffle of 0..k-1, swaps from the last
// position down). A coordinate with sign +1 starts at x* and steps up to
// x* + Delta, one with sign -1 the reverse.
struct MorrisDesign {
  int k = 0;             // parameters
  int trajectories = 0;  // r
  int levels = 0;        // p
  double delta = 0.0;    // Delta = p / (2 (p - 1)), in unit-cube coordinates
  // Grid level of every coordinate of every point, r (k+1) x k, in
  // {0, ..., p - 1}: the point is level / (p - 1), exactly on the grid.
  Eigen::MatrixXi grid_levels;
  // One entry per step, r k: the coordinate that moves and by how much
  // (+Delta or -Delta); the points' coordinates differ by it to round-off.
  std::vector<int> step_parameter;
  std::vector<double> step_delta;

  // Draws the design. Throws std::invalid_argument if k < 1, the options
  // are not valid or r (k + 1) exceeds an int.
  static MorrisDesign Create(int k, const MorrisOptions& options);

  int num_points() const { return trajectories * (k + 1); }
  // Row in Points() of trajectory t's point s, s in [0, k].
  int PointRow(int t, int s) const { return t * (k + 1) + s; }
  // Index into step_parameter / step_delta of trajectory t's step s, from
  // its point s to point s + 1, s in [0, k).
  int StepIndex(int t, int s) const { return t * k + s; }
  // All points, num_points() x k, trajectory by trajectory, in [0, 1].
  Eigen::MatrixXd Points() const;
};

struct MorrisEffect {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  // Over the parameter's elementary effects EE = (f(after) - f(before)) /
  // step_delta, in output units per unit of the unit-cube coordinate (per
  // whole parameter range; multiply by the range's width for per unit of
  // the parameter): mean, mean of |EE| (mu*), sample standard deviation
  // (n - 1). NaN without effects (sigma: with fewer than 2).
  double mu = kNaN, mu_star = kNaN, sigma = kNaN;
  int effects = 0;  // the effects used, r minus those that touched a failure
};

// One MorrisEffect per parameter, k, from f: one value per point of
// design.Points() in its order. A non-finite value (NaN: a failed
// evaluation) drops the (at most two) effects whose step starts or ends
// at its point; MorrisEffect::effects counts the rest. Throws
// std::invalid_argument if f.size() != design.num_points().
std::vector<MorrisEffect> EstimateMorris(const MorrisDesign& design, const Eigen::VectorXd& f);

// The parameters a screening keeps. per_output: one EstimateMorris result
// per output (each of the same k). Parameter i survives if, for some
// output o, mu*_io >= relative_threshold * max_i' mu*_i'o; an output whose
// largest mu* is 0 (it did not move) or NaN keeps nobody, and a NaN mu*
// (no effects: every step of the parameter touched a failure) does not
// count as evidence, so check MorrisEffect::effects before trusting a
// screening with failures. If more than max_survivors survive, those with
// the largest ratio mu*_io / max mu*_o (over outputs) are kept, ties to the
// lower index. Returned in ascending parameter order. A parameter that
// does not enter any output (mu* = 0 exactly) never survives.
// relative_threshold in [0, 1], e.g. 0.1 (0: every parameter that moves
// some output); max_survivors >= 1 (k: no cap). Throws
// std::invalid_argument for other values or unequal k.
std::vector<int> MorrisSurvivors(const std::vector<std::vector<MorrisEffect>>& per_output,
                                 double relative_threshold, int max_survivors);

}  // namespace rowflow::sensitivity
