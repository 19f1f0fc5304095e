// Derivative-based global sensitivity measures (DGSM): nu_i = E[(df/du_i)^2]
// over the unit hypercube, and the bound it gives on the total Sobol'
// index, S_Ti <= nu_i / (pi^2 V) (Sobol' & Kucherenko 2009, Theorem 2; the
// constant is the Poincare constant 1/pi^2 of the uniform distribution on
// [0,1]). With adjoint gradients one evaluation gives all k derivatives,
// so n samples bound all k total indices where Saltelli's design needs
// N (k + 2) evaluations; but the bound can be loose (12/pi^2 = 1.22 times
// S_Ti for a linear f, 2.27 times for u^3 of one variable, more for sharper
// nonlinearities), so it screens out, it does not rank.
//
// The coordinate is u, uniform on [0,1]^k, and the gradients must be df/du
// (for x = lower + (upper - lower) u: (upper - lower) df/dx). For inputs
// that are not uniform (e.g. normal) the caller maps u to x (x = F^-1(u),
// df/du = df/dx / p(x)); nu_i / (pi^2 V) is then still a bound, because u
// is uniform, but df/du grows without bound in the tails of such a
// distribution, and the bound with it. The bound for a normal x in its own
// coordinate (sigma^2 E[(df/dx)^2] / V) is a different formula, not this
// one.
//
// Sobol', Kucherenko (2009), Derivative based global sensitivity measures
// and their link with global sensitivity indices, Math. Comput. Simul. 79,
// 3009-3017.
//
// Determinism: UniformSamples is a function of (n, k, seed) alone, the same
// bits on every platform. Ownership: value types.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

namespace rowflow::sensitivity {

struct DgsmResult {
  // E[(df/du_i)^2], one per parameter, (output unit)^2: the mean over the
  // samples used of the squared derivative in the unit-cube coordinate.
  std::vector<double> nu;
  // nu_i / (pi^2 V): the bound on the total Sobol' index S_Ti, one per
  // parameter; NaN if V = 0 or fewer than 2 samples were used. An estimate
  // (nu and V both carry sampling error), not a guaranteed bound for
  // small n.
  std::vector<double> total_upper_bound;
  // V: the sample variance (n - 1) of f over the samples used, (output
  // unit)^2; NaN with fewer than 2.
  double variance = std::numeric_limits<double>::quiet_NaN();
  int samples = 0;  // rows supplied (failed ones included)
  int failed = 0;   // rows dropped: a non-finite gradient component or f
};

// The measures from samples at points uniform on [0,1]^k (e.g.
// UniformSamples): gradients_u is samples x k (row s: df/du at sample s),
// f the samples' values. A row with any non-finite gradient component or
// a non-finite f (NaN: a failed evaluation) is dropped from nu and V
// alike and counted in `failed`; with no rows left nu is NaN. Throws
// std::invalid_argument if f.size() != gradients_u.rows().
DgsmResult EstimateDgsm(const Eigen::MatrixXd& gradients_u, const Eigen::VectorXd& f);

// n x k points uniform on [0, 1): std::mt19937_64(seed)'s outputs, each
// mapped to (x >> 11) 2^-53, fill the matrix column by column (the same
// map and order as SaltelliDesign's A). Throws std::invalid_argument for
// n < 0 or k < 0.
Eigen::MatrixXd UniformSamples(int n, int k, uint64_t seed);

}  // namespace rowflow::sensitivity
