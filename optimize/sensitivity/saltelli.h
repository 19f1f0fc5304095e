// Variance-based global sensitivity on the unit hypercube [0,1]^k: the
// Saltelli design and the Sobol' first-order and total indices estimated
// from it.
//
// The model is a function f(u) of k independent coordinates u_i uniform in
// [0,1] (a caller maps u to its parameters: x = lower + (upper - lower) u,
// or an inverse CDF for non-uniform inputs). The design draws two
// independent N x k matrices A and B and asks for f at N (k + 2) points:
//
//   rows [0, N)                  A
//   rows [N, 2N)                 B
//   rows [(2 + i) N, (3 + i) N)  A_B^i, i = 0..k-1: A with column i from B
//
// (SaltelliDesign::Points() in this order; RowA, RowB, RowAB name a row).
// From those values, with f centred by the pooled mean of f(A), f(B) (so
// that an offset of the output, such as a mean speed of 5 m/s, adds no
// sampling noise; the estimators converge to the same values):
//
//   V    = sample variance of the 2M pooled values f(A)_j, f(B)_j
//   V_i  = 1/M sum_j f(B)_j (f(A_B^i)_j - f(A)_j)   (Saltelli et al. 2010)
//   V_Ti = 1/(2M) sum_j (f(A)_j - f(A_B^i)_j)^2     (Jansen 1999)
//   S_i  = V_i / V,  S_Ti = V_Ti / V
//
// over the M rows j that evaluated (see EstimateSobol). Confidence
// intervals are percentile bootstrap intervals over those rows.
//
// Saltelli, Annoni, Azzini, Campolongo, Ratto, Tarantola (2010), Variance
// based sensitivity analysis of model output. Design and estimator for the
// total sensitivity index, Comput. Phys. Commun. 181, 259-270. Jansen
// (1999), Analysis of variance designs for model output, Comput. Phys.
// Commun. 117, 35-43.
//
// Determinism: the design is a function of (k, N, seed) alone, the same
// bits on every platform (std::mt19937_64 is specified by the standard; the
// map to doubles and to integers is written here rather than left to the
// library's distributions); EstimateSobol runs on one thread, and its
// bootstrap draws from its own generator seeded from the same seed. Same
// inputs, same bits.
//
// Ownership: value types throughout; nothing is retained between calls.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace rowflow::sensitivity {

struct SaltelliOptions {
  // N, the rows of A and B; the design costs N (k + 2) evaluations. The
  // intervals narrow as 1/sqrt(N): on the Ishigami function (k = 3) the
  // 95 % intervals are 0.03 to 0.09 wide at N = 4096, 0.02 to 0.06 at 8192.
  int base_samples = 256;  // >= 8
  // Seeds the design (A and B) and, through a fixed transformation, the
  // bootstrap's generator.
  uint64_t seed = 1;
  // Bootstrap resamples of the rows for the confidence intervals; 0: no
  // intervals (their bounds are NaN). Cost: resamples x N (k + 2) flops,
  // negligible next to a model evaluation.
  int bootstrap_resamples = 500;  // >= 0
  // Coverage of the two-sided percentile intervals.
  double confidence = 0.95;  // in (0, 1)

  // False with a message naming the field, its value and the allowed range.
  bool IsValid(std::string* error) const;
};

// The two base matrices and the order of the points built from them.
struct SaltelliDesign {
  int k = 0;  // parameters (columns)
  int N = 0;  // base samples (rows of A and of B)
  // N x k each, u in [0, 1): std::mt19937_64(seed)'s outputs, each mapped
  // to (x >> 11) 2^-53, fill A column by column (column 0's N rows first),
  // then B the same way.
  Eigen::MatrixXd A, B;

  // Draws the design. Throws std::invalid_argument if k < 1, the options
  // are not valid or N (k + 2) exceeds an int.
  static SaltelliDesign Create(int k, const SaltelliOptions& options);

  // N (k + 2): the number of evaluations the design asks for.
  int num_points() const { return N * (k + 2); }
  // Row of Points() (and index into f) of A's row j, B's row j, and
  // A_B^i's row j; j in [0, N), i in [0, k).
  int RowA(int j) const { return j; }
  int RowB(int j) const { return N + j; }
  int RowAB(int i, int j) const { return (2 + i) * N + j; }
  // A with column i replaced by B's (N x k).
  Eigen::MatrixXd AB(int i) const;
  // All points, num_points() x k, in the order above.
  Eigen::MatrixXd Points() const;
};

struct SobolIndex {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  // First-order index S_i (the share of V that u_i explains alone) and its
  // percentile bootstrap interval [first_low, first_high].
  double first = kNaN, first_low = kNaN, first_high = kNaN;
  // Total index S_Ti (the share of V that involves u_i, interactions
  // included) and its interval.
  double total = kNaN, total_low = kNaN, total_high = kNaN;
};

struct SobolResult {
  // Pooled mean and sample variance of f(A), f(B) over the rows used, in
  // the output's unit and its square.
  double mean = SobolIndex::kNaN, variance = SobolIndex::kNaN;
  std::vector<SobolIndex> indices;  // one per parameter, k
  int evaluations = 0;  // values supplied, N (k + 2) (failed ones included)
  int failed = 0;       // rows j dropped (of N); M = N - failed were used
};

// The indices from f, one value per point of design.Points() in its order.
// A value that is NaN (or any non-finite value) marks a failed evaluation:
// row j is dropped as a whole, from V and from every index, if any of its
// k + 2 values f(A)_j, f(B)_j, f(A_B^0)_j .. f(A_B^{k-1})_j failed, so
// that all indices are estimated from the same rows and with the same V
// (the cost: one failed A_B^i point also discards row j's evidence on the
// other indices). result.failed counts the dropped rows.
//
// Confidence intervals: options.bootstrap_resamples times, M rows are drawn
// with replacement from the M rows used (std::mt19937_64(options.seed ^
// 0x5A17E11B00757A9E), unbiased integer draws) and every estimate
// recomputed, its own centring included; the interval runs between the
// (1 - confidence)/2 and (1 + confidence)/2 quantiles of the resampled
// estimates (linear interpolation between order statistics; resamples with
// zero variance are skipped). The intervals reflect the sampling error of
// the estimators, not a bias.
//
// Degenerate cases: V = 0 (a constant output over the rows used) or fewer
// than 2 rows used: every index and bound is NaN (mean and variance are
// still reported when defined). Estimates may fall slightly outside [0, 1]
// by sampling error (e.g. S_i < 0 for a parameter that does not matter);
// they are not clipped.
//
// Only options.seed, bootstrap_resamples and confidence are used (the
// design carries N). Throws std::invalid_argument if f.size() !=
// design.num_points() or the options are not valid.
SobolResult EstimateSobol(const SaltelliDesign& design, const Eigen::VectorXd& f,
                          const SaltelliOptions& options);

}  // namespace rowflow::sensitivity
