#include "adjoint/checkpointed_sweep.h"

#include <fmt/format.h>

namespace rowflow::adjoint {

bool CheckpointOptions::IsValid(std::string* error) const {
  if (budget_states < 2) {
    *error = fmt::format("checkpoint budget_states = {}: allowed >= 2 (x^0 and a working state)",
                         budget_states);
    return false;
  }
  return true;
}

}  // namespace rowflow::adjoint
