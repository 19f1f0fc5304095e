// Crash-safe file output: a reader (ParaView, a plotting script, the next run)
// sees either the previous complete file or the new complete file, never a
// truncated one, even if the solver is killed mid-write.
#pragma once

#include <filesystem>
#include <string_view>

#include <nlohmann/json.hpp>

namespace rowflow::io {

// Replaces `path` with exactly `contents` (bytes, written verbatim). The data
// goes to `<path>.tmp.<pid>` in the same directory, is fsync'ed, renamed over
// `path`, and the directory entry is fsync'ed. On failure the temporary is
// removed, `path` is left as it was, and std::runtime_error is thrown naming
// the path and the errno text. The directory must already exist.
// One writer per path per process: two threads writing the same path at once
// would share the temporary's name.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

// `value` serialized with nlohmann::json::dump(indent) plus a final newline,
// written with WriteFileAtomically. Serialization errors (invalid UTF-8 in a
// string) propagate as nlohmann::json::type_error before anything is written.
void WriteJsonAtomically(const std::filesystem::path& path, const nlohmann::json& value,
                         int indent = 2);

}  // namespace rowflow::io
