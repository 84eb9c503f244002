#include "engine/pick/pick_result.h"

namespace binpick {

const char* PickStatusName(PickStatus status) {
  switch (status) {
    case PickStatus::kGraspsFound: return "PICK_STATUS_GRASPS_FOUND";
    case PickStatus::kNoParts: return "PICK_STATUS_NO_PARTS";
    case PickStatus::kNotPickable: return "PICK_STATUS_NOT_PICKABLE";
    case PickStatus::kPoorImage: return "PICK_STATUS_POOR_IMAGE";
    default: return "PICK_STATUS_UNSPECIFIED";
  }
}

}  // namespace binpick
