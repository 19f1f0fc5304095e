#include "solver/io/memory_use.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace rowflow::io {
namespace {

using ::testing::HasSubstr;

// Sets an environment variable for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    ::setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (had_) ::setenv(name_.c_str(), old_.c_str(), 1);
    else ::unsetenv(name_.c_str());
  }

 private:
  std::string name_, old_;
  bool had_ = false;
};

TEST(MemoryUse, ResidentMemoryGrowsWithWhatTheProcessTouches) {
  const double before = ResidentBytes();
  ASSERT_GT(before, 1e6) << "a running test holds more than 1 MB";
  std::vector<char> block(64 << 20, 1);  // 64 MiB, every page written
  const double after = ResidentBytes();
  EXPECT_GT(after - before, 0.9 * block.size()) << "before " << before << " after " << after;
  EXPECT_GE(PeakResidentBytes(), after);
  EXPECT_THAT(MemoryUseText(), HasSubstr("RSS "));
  EXPECT_THAT(MemoryUseText(), HasSubstr("MB"));
}

TEST(MemoryUse, TheMachineHasSomeMemoryAvailable) {
  const MemoryLimit limit = AvailableMemory();
  EXPECT_GT(limit.bytes, 1e7) << limit.source;
  EXPECT_FALSE(limit.source.empty());
}

TEST(MemoryUse, TheUsersCapLowersTheLimitAndIsNamed) {
  ScopedEnv cap("ROWFLOW_MEMORY_LIMIT_MB", "5000");
  const MemoryLimit limit = AvailableMemory();
  // The cap less the resident memory at the call (which moves a little
  // between calls).
  EXPECT_LE(limit.bytes, 5e9);
  if (limit.source.find("ROWFLOW_MEMORY_LIMIT_MB") != std::string::npos) {
    EXPECT_GT(limit.bytes, 5e9 - 2.0 * ResidentBytes() - 1e6);
  }
  if (limit.bytes > 1e9) {
    EXPECT_THAT(limit.source, HasSubstr("ROWFLOW_MEMORY_LIMIT_MB = 5000"));
  }
}

TEST(MemoryUse, AnEstimateAboveTheLimitIsRefusedWithBothFigures) {
  ScopedEnv cap("ROWFLOW_MEMORY_LIMIT_MB", "2000");
  EXPECT_NO_THROW(CheckMemoryFits(1e8, "a small case"));
  try {
    CheckMemoryFits(3.5e9, "mesh.spacing_m = 0.01: about 4e6 triangles");
    FAIL() << "3.5 GB fit under a 2000 MB cap";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("mesh.spacing_m = 0.01: about 4e6 triangles need about 3.5 GB"));
    EXPECT_THAT(e.what(), HasSubstr("ROWFLOW_MEMORY_LIMIT_MB = 2000"));
  }
}

TEST(MemoryUse, ACapBelowWhatTheProcessHoldsLeavesNothing) {
  ScopedEnv cap("ROWFLOW_MEMORY_LIMIT_MB", "1");
  const MemoryLimit limit = AvailableMemory();
  EXPECT_EQ(limit.bytes, 0.0);
  EXPECT_THAT(limit.source, HasSubstr("ROWFLOW_MEMORY_LIMIT_MB = 1"));
  EXPECT_THROW(CheckMemoryFits(1.0, "one byte"), std::invalid_argument);
}

TEST(MemoryUse, AMalformedCapIsAnErrorNamingTheVariable) {
  for (const char* bad : {"lots", "-5", "0", "nan", "12MB"}) {
    ScopedEnv cap("ROWFLOW_MEMORY_LIMIT_MB", bad);
    try {
      AvailableMemory();
      FAIL() << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("ROWFLOW_MEMORY_LIMIT_MB"));
      EXPECT_THAT(e.what(), HasSubstr(bad));
    }
  }
}

TEST(MemoryUse, FormatsBytesInTheUnitThatReads) {
  EXPECT_EQ(FormatBytes(812e6), "812 MB");
  EXPECT_EQ(FormatBytes(9.8e9), "9.8 GB");
  EXPECT_EQ(FormatBytes(5e3), "5 kB");
  EXPECT_EQ(FormatBytes(INFINITY), "unbounded");
}

}  // namespace
}  // namespace rowflow::io
