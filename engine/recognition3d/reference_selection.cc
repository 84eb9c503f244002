#include "engine/recognition3d/reference_selection.h"

namespace binpick {

int32_t ReferenceSelection::Next(absl::FunctionRef<bool(int32_t)> claimed) {
  while (!exhausted()) {
    const int32_t r = order_[next_++];
    if (claimed(r)) continue;
    ++handed_out_;
    return r;
  }
  return -1;
}

}  // namespace binpick
