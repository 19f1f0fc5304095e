#include "solver/io/memory_use.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace rowflow::io {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The value of "Key:   1234 kB" in a /proc file, bytes; negative if absent.
double ProcField(const char* path, const std::string& key) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.compare(0, key.size(), key) != 0 || line.size() <= key.size() || line[key.size()] != ':')
      continue;
    std::istringstream fields(line.substr(key.size() + 1));
    double value = -1.0;
    std::string unit;
    fields >> value >> unit;
    if (!fields && !fields.eof()) return -1.0;
    return unit == "kB" ? value * 1024.0 : value;
  }
  return -1.0;
}

// A cgroup file holding one number of bytes ("max" or absent: negative).
double CgroupBytes(const char* path) {
  std::ifstream in(path);
  std::string word;
  if (!(in >> word) || word == "max") return -1.0;
  char* end = nullptr;
  const double v = std::strtod(word.c_str(), &end);
  return end && *end == '\0' && v >= 0 ? v : -1.0;
}

}  // namespace

MemoryLimit AvailableMemory() {
  MemoryLimit limit{kInf, "no limit known"};
  // A limit already exceeded (usage above it) leaves nothing available.
  auto consider = [&](double bytes, std::string source) {
    if (std::isfinite(bytes) && std::max(bytes, 0.0) < limit.bytes) limit = {std::max(bytes, 0.0), std::move(source)};
  };
  if (const double available = ProcField("/proc/meminfo", "MemAvailable"); available >= 0)
    consider(available, "MemAvailable in /proc/meminfo");
  const double v2_max = CgroupBytes("/sys/fs/cgroup/memory.max");
  if (v2_max >= 0)
    consider(v2_max - std::max(CgroupBytes("/sys/fs/cgroup/memory.current"), 0.0),
             "the cgroup's memory.max less its memory.current");
  const double v1_max = CgroupBytes("/sys/fs/cgroup/memory/memory.limit_in_bytes");
  // cgroup v1 reports "no limit" as a huge number (about 2^63).
  if (v1_max >= 0 && v1_max < 1e18)
    consider(v1_max - std::max(CgroupBytes("/sys/fs/cgroup/memory/memory.usage_in_bytes"), 0.0),
             "the cgroup's memory.limit_in_bytes less its memory.usage_in_bytes");
  if (const char* cap = std::getenv("ROWFLOW_MEMORY_LIMIT_MB"); cap && *cap) {
    char* end = nullptr;
    const double mb = std::strtod(cap, &end);
    if (!(end && *end == '\0' && mb > 0 && std::isfinite(mb)))
      throw std::invalid_argument(fmt::format(
          "ROWFLOW_MEMORY_LIMIT_MB = '{}' in the environment: allowed a number of megabytes > 0",
          cap));
    const double resident = ResidentBytes();
    consider(mb * 1e6 - resident,
             fmt::format("ROWFLOW_MEMORY_LIMIT_MB = {} less this process's {}", cap, FormatBytes(resident)));
  }
  return limit;
}

double ResidentBytes() { return std::max(ProcField("/proc/self/status", "VmRSS"), 0.0); }
double PeakResidentBytes() { return std::max(ProcField("/proc/self/status", "VmHWM"), 0.0); }

std::string MemoryUseText() { return "RSS " + FormatBytes(ResidentBytes()); }

std::string FormatBytes(double bytes) {
  if (!(bytes < kInf)) return "unbounded";
  if (bytes >= 1e9) return fmt::format("{:.3g} GB", bytes / 1e9);
  if (bytes >= 1e6) return fmt::format("{:.0f} MB", bytes / 1e6);
  return fmt::format("{:.0f} kB", bytes / 1e3);
}

void CheckMemoryFits(double estimate_bytes, const std::string& what) {
  const MemoryLimit limit = AvailableMemory();
  if (estimate_bytes <= limit.bytes) return;
  throw std::invalid_argument(fmt::format("{} need about {}, more than the {} available ({})", what,
                                          FormatBytes(estimate_bytes), FormatBytes(limit.bytes),
                                          limit.source));
}

}  // namespace rowflow::io
