#pragma once
// StopCheck: asks a long computation's caller whether to go on. It answers OK to continue, or the status the
// computation returns at once (DEADLINE_EXCEEDED when the call's deadline has passed, CANCELLED when the client
// cancelled it). The engine calls it between stages and every few thousand items of its long loops; an empty
// StopCheck never stops. Called on the computing thread; must be cheap (a clock read, an atomic load).

#include <functional>

#include "absl/status/status.h"

namespace binpick {

using StopCheck = std::function<absl::Status()>;

// stop() when set, else OK.
inline absl::Status CheckStop(const StopCheck& stop) {
  return stop ? stop() : absl::OkStatus();
}

}  // namespace binpick
