#include "engine/grasp/grasp_plan.h"

namespace binpick {

const char* GraspRejectionName(GraspRejection reason) {
  switch (reason) {
    case GraspRejection::kUnspecified: return "UNSPECIFIED";
    case GraspRejection::kLowConfidence: return "LOW_CONFIDENCE";
    case GraspRejection::kTilt: return "TILT";
    case GraspRejection::kCloudCollision: return "CLOUD_COLLISION";
    case GraspRejection::kBinCollision: return "BIN_COLLISION";
    case GraspRejection::kApproachPath: return "APPROACH_PATH";
    case GraspRejection::kRetreatPath: return "RETREAT_PATH";
    case GraspRejection::kNoSeal: return "NO_SEAL";
    case GraspRejection::kNotPlanned: return "NOT_PLANNED";
  }
  return "UNSPECIFIED";
}

const char* PickVerdictName(PickVerdict verdict) {
  switch (verdict) {
    case PickVerdict::kGraspsFound: return "GRASPS_FOUND";
    case PickVerdict::kBinEmpty: return "BIN_EMPTY";
    case PickVerdict::kNoPickablePart: return "NO_PICKABLE_PART";
  }
  return "UNSPECIFIED";
}

}  // namespace binpick
