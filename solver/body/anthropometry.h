// Body-segment mass fractions of de Leva (1996), "Adjustments to
// Zatsiorsky-Seluyanov's segment inertia parameters", J. Biomech. 29(9),
// 1223-1230, Table 4. Paired segments (thighs, shanks, feet, upper arms,
// forearms, hands) are lumped into one point mass each, since the motion is
// planar and symmetric about the boat's centre plane.
#pragma once

#include <array>
#include <string>

namespace rowflow {

enum class Segment { kHead, kTrunk, kUpperArms, kForearms, kHands, kThighs, kShanks, kFeet };
inline constexpr int kNumSegments = 8;

enum class Sex { kMale, kFemale };

// Throws std::invalid_argument naming the value for anything but "male" and
// "female".
Sex ParseSex(const std::string& name);
const char* SegmentName(Segment s);

// Fraction of body mass per (lumped) segment, summing to 1 within the
// table's rounding (1e-4).
std::array<double, kNumSegments> SegmentMassFractions(Sex sex);

}  // namespace rowflow
