// Versioned, checksummed binary files: the envelope of every binary state
// rowflow writes for a later run to read (scull checkpoints, a study's
// start state). Layout, little-endian:
//   "<kind> v<version>\n"      the magic line: what the file is and its format
//   uint64 payload bytes
//   uint64 XXH3-64 of the payload (io/checksum.h)
//   payload
// Reading checks each in turn and names the file and the first thing wrong:
// another kind of file, another format version, a truncated or extended
// file, a checksum that does not match the contents.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace rowflow::io {

// The whole file's bytes for `payload` (no I/O).
std::string Seal(std::string_view kind, int version, std::string_view payload);

// Writes Seal(kind, version, payload) atomically (io/atomic_file.h).
void WriteSealedFile(const std::filesystem::path& path, std::string_view kind, int version,
                     std::string_view payload);

// The payload of `bytes` read as a sealed file of `kind` at `version`;
// std::runtime_error starting with `name` (the path, for a file) otherwise.
std::string Unseal(std::string_view bytes, std::string_view kind, int version, const std::string& name);

// Reads `path` and unseals it; std::runtime_error naming the path when it
// cannot be read or is not a sound sealed file of `kind` at `version`.
std::string ReadSealedFile(const std::filesystem::path& path, std::string_view kind, int version);

}  // namespace rowflow::io
