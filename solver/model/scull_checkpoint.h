// Checkpoints of a scull run: the whole ScullState (both time levels of the
// body, the flow wrench history, the flow field, the hull samples and the
// constraint solver's carried preconditioner, ScullModel::CaptureSolverState)
// in a binary file, so that a run restarted from it continues bit for bit as the
// uninterrupted run would (the doubles are stored as their bytes).
//
// File layout (little-endian, as the machines this runs on): the magic line
// "rowflow scull checkpoint v1\n", then a compatibility block (mode, number
// of cells, edges and layers, the time step as bytes, the number of rowers)
// and the state's fields in declaration order, each vector preceded by its
// length; the state's own time step is the block's. Reading checks the block against the model: a checkpoint is only
// valid for the same mesh, layers, time step and crew size.
#pragma once

#include <filesystem>

#include "solver/model/scull_model.h"

namespace rowflow {

// Writes atomically (io/atomic_file.h); throws std::runtime_error naming the
// path on failure.
void WriteScullCheckpoint(const std::filesystem::path& path, const ScullModel& model,
                          const ScullState& state);

// Throws std::runtime_error naming the path and the first mismatch (not a
// checkpoint, truncated, other mesh, layers, time step or crew) on failure.
ScullState ReadScullCheckpoint(const std::filesystem::path& path, const ScullModel& model);

}  // namespace rowflow
