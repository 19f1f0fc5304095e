// Checksums of stored state: XXH3-64 (libxxhash), the hash every durable
// file of rowflow carries so that a flipped bit, a torn copy or a file from
// another program is refused instead of read as a different state.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace rowflow::io {

// XXH3-64 of `bytes` (seed 0): the same value on every machine and build.
std::uint64_t Checksum64(std::string_view bytes);

// Checksum64 as 16 lower-case hex digits.
std::string ChecksumHex(std::string_view bytes);

}  // namespace rowflow::io
