// The resident memory a flow case's solver will hold, estimated before it is
// built, so that a case too large for the machine is refused at once with
// its estimate and the limit (io/memory_use.h) instead of failing, or being
// killed, after its mesh and factorizations have been built.
//
// The estimate is empirical: peak resident memory of `rowflow simulate` on
// the quad case (implicit coupling, subgrid 4, boat-fixed frame) less the
// process's 61 MB of code and libraries, measured on meshes of 6.5k to 956k
// triangles: 1.91 kB per triangle (6.5k to 82k, one layer; 2 or 3
// hydrostatic layers within 2 %), 1.59 kB at 956k, 3.1 kB with the
// non-hydrostatic correction on two layers (21k). kBytesPerTriangle carries
// a 15 % margin above the largest.
#pragma once

#include <string>

#include "solver/model/case_config.h"

namespace rowflow {

inline constexpr double kBytesPerTriangle = 2200.0;

// Estimated bytes for a flow case of `triangles` triangles under `config`
// (layers and pressure model).
double EstimateFlowCaseBytes(double triangles, const CaseConfig& config);

// Throws std::invalid_argument (io::CheckMemoryFits) when the case's flow
// solver on `triangles` triangles cannot fit in the memory available,
// naming the mesh keys that set its size.
void CheckFlowCaseMemory(double triangles, const CaseConfig& config);

}  // namespace rowflow
