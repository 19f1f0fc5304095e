// Template implementation of adjoint/checkpointed_sweep.h; include that.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace rowflow::adjoint {

namespace internal {

// Forward steps an optimal schedule needs to reverse l steps with s
// snapshots (x^a among them, plus one working state): with t the smallest
// integer such that C(s + t, s) >= l, T = t l - C(s + t, t - 1) (Griewank
// 1992; T(l, 1) = l (l - 1) / 2, T(l, s >= l) = l - 1).
inline long long BinomialSweepSteps(long long l, int s) {
  if (l <= 1) return 0;
  if (s <= 1) return l * (l - 1) / 2;
  // beta(s, t) = C(s + t, s), grown in t until it reaches l.
  int t = 0;
  double beta = 1.0;
  while (beta < static_cast<double>(l)) {
    ++t;
    beta = beta * (s + t) / t;
  }
  // C(s + t, t - 1) = beta(s, t) * t / (s + 1).
  const double c = beta * t / (s + 1);
  return t * l - static_cast<long long>(std::llround(c));
}

// The first checkpoint's offset m in [1, l) minimizing
// m + T(l - m, s - 1) + T(m, s).
inline int OptimalSplit(int l, int s) {
  int best_m = 1;
  long long best = -1;
  for (int m = 1; m < l; ++m) {
    const long long cost = m + BinomialSweepSteps(l - m, s - 1) + BinomialSweepSteps(m, s);
    if (best < 0 || cost < best) {
      best = cost;
      best_m = m;
    }
  }
  return best_m;
}

template <typename State>
class Reverser {
 public:
  Reverser(const SweepSteps<State>& steps, int budget) : steps_(steps), budget_(budget) {}

  // Reverses [a, b) given x^a; `held` states are held by the callers above
  // (x^a among them), so budget_ - held more may be taken here.
  void Run(int a, const State& x_a, int b, int held) {
    peak_ = std::max(peak_, held);
    const int free = budget_ - held;
    if (b - a == 1) {
      steps_.reverse(a, x_a);
      return;
    }
    if (free >= b - a - 1) {
      // Store x^{a+1} ... x^{b-1}, then go back.
      std::vector<State> xs;
      xs.reserve(b - a - 1);
      const State* prev = &x_a;
      for (int n = a; n < b - 1; ++n) {
        xs.push_back(steps_.step(n, *prev));
        ++forward_;
        prev = &xs.back();
      }
      peak_ = std::max(peak_, held + static_cast<int>(xs.size()));
      for (int n = b - 1; n > a; --n) steps_.reverse(n, xs[n - a - 1]);
      steps_.reverse(a, x_a);
      return;
    }
    if (free <= 1) {
      // x^a and one working state: recompute each state from x^a
      // (quadratic).
      for (int n = b - 1; n > a; --n) {
        State x = x_a;
        for (int k = a; k < n; ++k) {
          x = steps_.step(k, x);
          ++forward_;
        }
        peak_ = std::max(peak_, held + 1);
        steps_.reverse(n, x);
      }
      steps_.reverse(a, x_a);
      return;
    }
    // Binomial split (Griewank): advance m steps, keep x^{a+m}, reverse the
    // tail with one snapshot fewer, then the head with as many.
    const int m = a + OptimalSplit(b - a, free);
    State x_m = x_a;
    for (int k = a; k < m; ++k) {
      x_m = steps_.step(k, x_m);
      ++forward_;
    }
    Run(m, x_m, b, held + 1);
    Run(a, x_a, m, held);
  }

  long long forward_steps() const { return forward_; }
  int peak() const { return peak_; }

 private:
  const SweepSteps<State>& steps_;
  int budget_;
  long long forward_ = 0;
  int peak_ = 0;
};

}  // namespace internal

template <typename State>
CheckpointSummary ReverseSweep(const State& x0, int num_steps, const CheckpointOptions& options,
                               const SweepSteps<State>& steps) {
  CheckpointSummary s;
  s.steps = num_steps;
  if (num_steps <= 0) return s;
  internal::Reverser<State> r(steps, std::max(options.budget_states, 2));
  r.Run(0, x0, num_steps, 1);
  s.max_states_held = r.peak();
  s.forward_steps = r.forward_steps();
  s.recompute_factor = static_cast<double>(s.forward_steps) / num_steps;
  return s;
}

}  // namespace rowflow::adjoint
