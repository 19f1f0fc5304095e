#include "optimize/calibration/netcdf_classic_header.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <vector>

namespace rowflow::calibration {

namespace {

// The header's tags (the specification's NC_DIMENSION, NC_VARIABLE,
// NC_ATTRIBUTE; ABSENT is a zero tag with zero elements).
constexpr uint32_t kDimensionTag = 0x0A, kVariableTag = 0x0B, kAttributeTag = 0x0C;
// NetCDF-C's own limit on names (NC_MAX_NAME).
constexpr uint64_t kMaxNameBytes = 256;
// The header is checked within the file's first 16 MiB.
constexpr uint64_t kReadBytes = 16u << 20;

// A reader over the file's first bytes that fails (sets `error`) instead of
// reading past the file's end; big-endian, as the format is. A header that
// goes on past the bytes read (the first kReadBytes) is not checked further.
class Header {
 public:
  Header(std::vector<unsigned char> bytes, uint64_t file_bytes, int version)
      : bytes_(std::move(bytes)), file_bytes_(file_bytes), version_(version) {}

  // False once the header failed or ran past the bytes read.
  bool ok() const { return error_.empty() && !beyond_read_; }
  const std::string& error() const { return error_; }
  size_t at() const { return at_; }

  uint64_t U32() { return Unsigned(4); }
  // A NON_NEG count: 4 bytes, 8 in CDF-5.
  uint64_t Count() { return Unsigned(version_ == 5 ? 8 : 4); }
  // A data offset: 4 bytes in CDF-1, 8 in CDF-2 and CDF-5.
  uint64_t Offset() { return Unsigned(version_ == 1 ? 4 : 8); }
  int version() const { return version_; }

  // Skips `n` items of `item_bytes` bytes, padded to 4, refusing them unless
  // they lie inside the file.
  void Skip(uint64_t n, uint64_t item_bytes, const std::string& what) {
    if (!ok()) return;
    const uint64_t left = file_bytes_ - at_;
    if (item_bytes != 0 && n > left / item_bytes) {
      Fail(fmt::format("{} declares {} values of {} byte(s) at byte {}, past the file's end ({} bytes)", what, n,
                       item_bytes, at_, file_bytes_));
      return;
    }
    const uint64_t padded = (n * item_bytes + 3) / 4 * 4;
    if (padded > left) {
      Fail(fmt::format("{} at byte {} runs past the file's end ({} bytes)", what, at_, file_bytes_));
      return;
    }
    at_ += padded;
    beyond_read_ = at_ > bytes_.size();
  }
  // Checks that `n` items of at least `min_item_bytes` each can follow.
  void Fits(uint64_t n, uint64_t min_item_bytes, const std::string& what) {
    if (ok() && n > (file_bytes_ - at_) / min_item_bytes)
      Fail(fmt::format("{} declares {} entries at byte {}, more than the file's remaining {} bytes can hold", what, n,
                       at_, file_bytes_ - at_));
  }
  std::string Name(const std::string& what) {
    const uint64_t n = Count();
    if (!ok()) return {};
    if (n == 0 || n > kMaxNameBytes) {
      Fail(fmt::format("{} has a name of {} bytes at byte {} (allowed 1 to {})", what, n, at_, kMaxNameBytes));
      return {};
    }
    const size_t begin = at_;
    Skip(n, 1, what + "'s name");
    return ok() ? std::string(bytes_.begin() + begin, bytes_.begin() + begin + n) : std::string("?");
  }
  void Fail(std::string message) {
    if (ok()) error_ = "NetCDF header: " + std::move(message);
  }

 private:
  uint64_t Unsigned(int width) {
    if (!ok()) return 0;
    if (file_bytes_ - at_ < static_cast<uint64_t>(width)) {
      Fail(fmt::format("ends at byte {} inside a {}-byte field (the file has {} bytes)", at_, width, file_bytes_));
      return 0;
    }
    if (bytes_.size() - at_ < static_cast<size_t>(width)) {
      beyond_read_ = true;
      return 0;
    }
    uint64_t v = 0;
    for (int k = 0; k < width; ++k) v = v << 8 | bytes_[at_ + k];
    at_ += width;
    return v;
  }

  std::vector<unsigned char> bytes_;  // the file's first bytes
  uint64_t file_bytes_;
  int version_;
  size_t at_ = 4;  // past the magic
  bool beyond_read_ = false;
  std::string error_;
};

// Bytes of one value of an external type; 0 for an unknown type.
uint64_t TypeBytes(uint64_t type, int version) {
  switch (type) {
    case 1: case 2: return 1;   // NC_BYTE, NC_CHAR
    case 3: return 2;           // NC_SHORT
    case 4: case 5: return 4;   // NC_INT, NC_FLOAT
    case 6: return 8;           // NC_DOUBLE
    default: break;
  }
  if (version != 5) return 0;
  switch (type) {
    case 7: return 1;              // NC_UBYTE
    case 8: return 2;              // NC_USHORT
    case 9: return 4;              // NC_UINT
    case 10: case 11: return 8;    // NC_INT64, NC_UINT64
    default: return 0;
  }
}

// A list's tag and element count; false (and no error) for ABSENT.
bool ListHead(Header& h, uint32_t tag, const std::string& what, uint64_t* n) {
  const size_t where = h.at();
  const uint64_t t = h.U32();
  *n = h.Count();
  if (!h.ok()) return false;
  if (t == 0 && *n == 0) return false;
  if (t != tag) {
    h.Fail(fmt::format("{} at byte {} has tag {:#x} (expected {:#x}, or 0 with no entries)", what, where, t, tag));
    return false;
  }
  return true;
}

void Attributes(Header& h, const std::string& owner) {
  uint64_t n = 0;
  if (!ListHead(h, kAttributeTag, "the attribute list of " + owner, &n)) return;
  // An attribute is at least a name (count and 4 bytes), a type and a count.
  h.Fits(n, 16, "the attribute list of " + owner);
  for (uint64_t k = 0; k < n && h.ok(); ++k) {
    const std::string name = h.Name(fmt::format("attribute {} of {}", k, owner));
    const uint64_t type = h.U32();
    const uint64_t values = h.Count();
    if (!h.ok()) return;
    const uint64_t bytes = TypeBytes(type, h.version());
    if (bytes == 0) {
      h.Fail(fmt::format("attribute '{}' of {} has type {}, not a type of the CDF-{} format", name, owner, type,
                         h.version()));
      return;
    }
    h.Skip(values, bytes, fmt::format("attribute '{}' of {}", name, owner));
  }
}

}  // namespace

std::string ClassicHeaderError(const std::filesystem::path& path) {
  std::error_code ec;
  const uint64_t file_bytes = std::filesystem::file_size(path, ec);
  std::ifstream in(path, std::ios::binary);
  if (ec || !in) return {};
  std::vector<unsigned char> bytes(std::min<uint64_t>(file_bytes, kReadBytes));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  bytes.resize(static_cast<size_t>(in.gcount()));
  if (bytes.size() < 4 || bytes[0] != 'C' || bytes[1] != 'D' || bytes[2] != 'F') return {};
  const int version = bytes[3];
  if (version != 1 && version != 2 && version != 5)
    return fmt::format("NetCDF header: classic format version {} (allowed 1, 2 or 5)", version);
  Header h(std::move(bytes), file_bytes, version);
  h.Count();  // numrecs (or STREAMING)
  uint64_t n = 0;
  if (ListHead(h, kDimensionTag, "the dimension list", &n)) {
    h.Fits(n, 12, "the dimension list");
    for (uint64_t k = 0; k < n && h.ok(); ++k) {
      h.Name(fmt::format("dimension {}", k));
      h.Count();
    }
  }
  const uint64_t dimensions = n;
  Attributes(h, "the file");
  if (h.ok() && ListHead(h, kVariableTag, "the variable list", &n)) {
    h.Fits(n, 24, "the variable list");
    for (uint64_t k = 0; k < n && h.ok(); ++k) {
      const std::string name = h.Name(fmt::format("variable {}", k));
      const std::string owner = fmt::format("variable '{}'", name);
      const uint64_t rank = h.Count();
      h.Fits(rank, version == 5 ? 8 : 4, "the dimensions of " + owner);
      for (uint64_t d = 0; d < rank && h.ok(); ++d)
        if (const uint64_t id = h.Count(); h.ok() && id >= dimensions)
          h.Fail(fmt::format("{} names dimension {}, of {} declared", owner, id, dimensions));
      Attributes(h, owner);
      const uint64_t type = h.U32();
      if (h.ok() && TypeBytes(type, version) == 0)
        h.Fail(fmt::format("{} has type {}, not a type of the CDF-{} format", owner, type, version));
      h.Count();   // vsize
      h.Offset();  // begin
    }
  }
  return h.error();
}

}  // namespace rowflow::calibration
