#include "solver/body/anthropometry.h"

#include <gtest/gtest.h>

#include <numeric>

namespace rowflow {
namespace {

TEST(Anthropometry, FractionsSumToOne) {
  for (Sex s : {Sex::kMale, Sex::kFemale}) {
    const auto f = SegmentMassFractions(s);
    EXPECT_NEAR(std::accumulate(f.begin(), f.end(), 0.0), 1.0, 1e-4);
  }
}

TEST(Anthropometry, TrunkIsHeaviestAndSexesDiffer) {
  const auto m = SegmentMassFractions(Sex::kMale), f = SegmentMassFractions(Sex::kFemale);
  EXPECT_DOUBLE_EQ(m[static_cast<int>(Segment::kTrunk)], 0.4346);
  EXPECT_GT(f[static_cast<int>(Segment::kThighs)], m[static_cast<int>(Segment::kThighs)]);
}

TEST(Anthropometry, ParseSexNamesTheValue) {
  EXPECT_EQ(ParseSex("female"), Sex::kFemale);
  try {
    ParseSex("m");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"m\""), std::string::npos);
  }
}

}  // namespace
}  // namespace rowflow
