#include "solver/io/sealed_file.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "solver/io/atomic_file.h"
#include "solver/io/checksum.h"

namespace rowflow::io {

namespace {

std::string MagicLine(std::string_view kind, int version) { return fmt::format("{} v{}\n", kind, version); }

void AppendU64(std::string& out, std::uint64_t v) {
  for (int b = 0; b < 8; ++b) out.push_back(static_cast<char>((v >> (8 * b)) & 0xff));
}

std::uint64_t ReadU64(std::string_view bytes) {
  std::uint64_t v = 0;
  for (int b = 0; b < 8; ++b) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[b])) << (8 * b);
  return v;
}

// The printable start of `bytes` (up to its first newline), for messages.
std::string Printable(std::string_view bytes) {
  std::string s;
  for (char c : bytes.substr(0, 64)) {
    if (c == '\n') break;
    s += (c >= 32 && c < 127) ? c : '?';
  }
  return s;
}

}  // namespace

std::string Seal(std::string_view kind, int version, std::string_view payload) {
  std::string out = MagicLine(kind, version);
  AppendU64(out, payload.size());
  AppendU64(out, Checksum64(payload));
  out.append(payload.data(), payload.size());
  return out;
}

void WriteSealedFile(const std::filesystem::path& path, std::string_view kind, int version,
                     std::string_view payload) {
  WriteFileAtomically(path, Seal(kind, version, payload));
}

std::string Unseal(std::string_view bytes, std::string_view kind, int version, const std::string& name) {
  const std::string prefix = fmt::format("{} v", kind);
  if (bytes.substr(0, prefix.size()) != prefix)
    throw std::runtime_error(fmt::format("{}: not a {} (it starts with '{}')", name, kind, Printable(bytes)));
  const std::string magic = MagicLine(kind, version);
  if (bytes.substr(0, magic.size()) != magic)
    throw std::runtime_error(fmt::format("{}: a {} of another format version ('{}'; this rowflow reads v{})",
                                         name, kind, Printable(bytes), version));
  const size_t head = magic.size() + 16;
  if (bytes.size() < head)
    throw std::runtime_error(fmt::format("{}: truncated {} ({} bytes, the header alone is {})", name, kind,
                                         bytes.size(), head));
  const std::uint64_t size = ReadU64(bytes.substr(magic.size()));
  const std::uint64_t sum = ReadU64(bytes.substr(magic.size() + 8));
  if (size != bytes.size() - head)
    throw std::runtime_error(fmt::format("{}: {} has {} payload bytes, its header says {} ({})", name, kind,
                                         bytes.size() - head, size,
                                         size > bytes.size() - head ? "truncated" : "extended or corrupt"));
  const std::string_view payload = bytes.substr(head);
  const std::uint64_t actual = Checksum64(payload);
  if (actual != sum)
    throw std::runtime_error(fmt::format("{}: corrupt {}: checksum {:016x} in the header, {:016x} of the "
                                         "contents",
                                         name, kind, sum, actual));
  return std::string(payload);
}

std::string ReadSealedFile(const std::filesystem::path& path, std::string_view kind, int version) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw std::runtime_error(fmt::format("{}: cannot open the {}: {}", path.string(), kind, std::strerror(errno)));
  std::ostringstream buf;
  buf << in.rdbuf();
  if (in.bad()) throw std::runtime_error(fmt::format("{}: cannot read the {}", path.string(), kind));
  return Unseal(buf.str(), kind, version, path.string());
}

}  // namespace rowflow::io
