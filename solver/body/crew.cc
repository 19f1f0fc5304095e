#include "solver/body/crew.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace rowflow {

template <>
bool CrewOptionsT<double>::IsValid(std::string* error) const {
  if (!stroke.IsValid(error) || !oars.IsValid(error)) return false;
  for (size_t i = 0; i < rowers.size(); ++i)
    if (!(rowers[i].phase_offset >= -0.5 && rowers[i].phase_offset <= 0.5)) {
      *error = fmt::format("crew.phase_offsets[{}] = {}: allowed [-0.5, 0.5] (fraction of the "
                           "cycle)",
                           i, rowers[i].phase_offset);
      return false;
    }
  return true;
}

template class CrewT<double>;

}  // namespace rowflow
