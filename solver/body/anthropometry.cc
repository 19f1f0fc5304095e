#include "solver/body/anthropometry.h"

#include <stdexcept>

namespace rowflow {

Sex ParseSex(const std::string& name) {
  if (name == "male") return Sex::kMale;
  if (name == "female") return Sex::kFemale;
  throw std::invalid_argument("sex = \"" + name + "\": allowed values are \"male\", \"female\"");
}

const char* SegmentName(Segment s) {
  static const char* names[kNumSegments] = {"head", "trunk",  "upper_arms", "forearms",
                                            "hands", "thighs", "shanks",     "feet"};
  return names[static_cast<int>(s)];
}

std::array<double, kNumSegments> SegmentMassFractions(Sex sex) {
  // de Leva (1996) Table 4, per single segment, percent of body mass; the
  // paired ones doubled here.
  if (sex == Sex::kMale)
    return {0.0694, 0.4346, 2 * 0.0271, 2 * 0.0162, 2 * 0.0061, 2 * 0.1416, 2 * 0.0433,
            2 * 0.0137};
  return {0.0668, 0.4257, 2 * 0.0255, 2 * 0.0138, 2 * 0.0056, 2 * 0.1478, 2 * 0.0481,
          2 * 0.0129};
}

}  // namespace rowflow
