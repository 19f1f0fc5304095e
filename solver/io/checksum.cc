#include "solver/io/checksum.h"

#include <fmt/format.h>
#include <xxhash.h>

namespace rowflow::io {

std::uint64_t Checksum64(std::string_view bytes) {
  return static_cast<std::uint64_t>(XXH3_64bits(bytes.data(), bytes.size()));
}

std::string ChecksumHex(std::string_view bytes) { return fmt::format("{:016x}", Checksum64(bytes)); }

}  // namespace rowflow::io
