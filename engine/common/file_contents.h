#pragma once
// Whole-file reads for CLIs, tools, tests and benchmarks (the engine itself takes bytes, never paths).

#include <string>

#include "absl/status/statusor.h"

namespace binpick {

// The bytes of the file at `path`; NOT_FOUND when it cannot be opened, DATA_LOSS when the read fails midway.
absl::StatusOr<std::string> ReadFileContents(const std::string& path);

}  // namespace binpick
