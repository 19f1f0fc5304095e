#include "solver/io/sealed_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "solver/io/checksum.h"

namespace rowflow::io {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(const std::string& bytes) {
  try {
    Unseal(bytes, "test state", 3, "f.bin");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(Checksum, KnownValues) {
  // XXH3-64 with seed 0 (the xxHash reference's test vectors).
  EXPECT_EQ(Checksum64(""), 0x2d06800538d394c2ULL);
  EXPECT_EQ(ChecksumHex(""), "2d06800538d394c2");
  EXPECT_NE(Checksum64("a"), Checksum64("b"));
}

TEST(SealedFile, RoundTripsThePayload) {
  std::string payload = "abc";
  payload.push_back('\0');
  payload += "\xff\n";
  const std::string sealed = Seal("test state", 3, payload);
  EXPECT_EQ(sealed.rfind("test state v3\n", 0), 0u);
  EXPECT_EQ(Unseal(sealed, "test state", 3, "f.bin"), payload);
  EXPECT_EQ(Unseal(Seal("test state", 3, ""), "test state", 3, "f.bin"), "");
}

TEST(SealedFile, EveryRefusalNamesTheFileAndTheCause) {
  const std::string sealed = Seal("test state", 3, "0123456789");
  EXPECT_THAT(ErrorOf("something else"), HasSubstr("f.bin: not a test state"));
  EXPECT_THAT(ErrorOf(Seal("test state", 2, "0123456789")), HasSubstr("another format version"));
  EXPECT_THAT(ErrorOf(sealed.substr(0, 20)), HasSubstr("truncated"));
  EXPECT_THAT(ErrorOf(sealed.substr(0, sealed.size() - 1)), HasSubstr("truncated"));
  EXPECT_THAT(ErrorOf(sealed + "x"), HasSubstr("extended or corrupt"));
  std::string flipped = sealed;
  flipped.back() ^= 0x01;
  EXPECT_THAT(ErrorOf(flipped), HasSubstr("corrupt test state: checksum"));
}

TEST(SealedFile, EverySingleBitFlipIsRefused) {
  const std::string sealed = Seal("test state", 3, std::string(200, 'x') + "payload");
  int accepted = 0;
  for (size_t byte = 0; byte < sealed.size(); ++byte)
    for (int bit = 0; bit < 8; ++bit) {
      std::string s = sealed;
      s[byte] = static_cast<char>(s[byte] ^ (1 << bit));
      accepted += ErrorOf(s).empty();
    }
  EXPECT_EQ(accepted, 0);
}

TEST(SealedFile, MissingFileIsNamed) {
  try {
    ReadSealedFile("/nonexistent/dir/state.bin", "test state", 3);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/dir/state.bin: cannot open the test state"));
  }
}

}  // namespace
}  // namespace rowflow::io
