// The process's memory and the machine's: what a run may still allocate
// before it starts (so that a case too large for the machine is refused with
// its estimate instead of being killed by the kernel hours later), and what
// the process holds now, for progress lines.
//
// All figures are bytes of resident memory (RAM), read from Linux's /proc
// and cgroup files; on a system without them the limit is unbounded and the
// resident figures are 0.
#pragma once

#include <string>

namespace rowflow::io {

struct MemoryLimit {
  // Bytes a new allocation can count on: the least of
  //  - MemAvailable in /proc/meminfo (free memory plus reclaimable caches);
  //  - the cgroup's limit less its usage (cgroup v2 memory.max and
  //    memory.current, or v1 memory.limit_in_bytes and memory.usage_in_bytes),
  //    for containers and batch schedulers;
  //  - ROWFLOW_MEMORY_LIMIT_MB in the environment (a cap the user sets, e.g.
  //    on a shared node), less this process's resident memory.
  // +infinity when none of them is known.
  double bytes = 0.0;
  std::string source;  // which of the above set `bytes`, for messages
};
MemoryLimit AvailableMemory();

// This process's resident set now (VmRSS) and at its peak (VmHWM), bytes.
double ResidentBytes();
double PeakResidentBytes();

// "RSS 104 MB": this process's resident memory, for progress lines.
std::string MemoryUseText();

// Refuses a run whose estimated memory exceeds AvailableMemory(): throws
// std::invalid_argument with `what` (what needs the memory, and the key that
// sets its size), the estimate and the limit with its source, e.g.
// "mesh.spacing_m = 0.01: about 4.1e6 triangles need about 9.8 GB, more than
// the 3.2 GB available (MemAvailable in /proc/meminfo)".
void CheckMemoryFits(double estimate_bytes, const std::string& what);

// "812 MB", "9.8 GB".
std::string FormatBytes(double bytes);

}  // namespace rowflow::io
