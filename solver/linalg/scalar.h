// The value part of a scalar that is either a double or a ceres::Jet, for
// the discrete choices (table lookups, branches) that templated model code
// makes on it: the choice is taken at the value, so a Jet differentiates
// the branch it is in.
#pragma once

#include <type_traits>

namespace rowflow {

template <typename T>
double ValueOf(const T& x) {
  if constexpr (std::is_arithmetic_v<T>) return static_cast<double>(x);
  else return x.a;
}

}  // namespace rowflow
