#include "engine/recognition2d/planar_detection.h"

namespace binpick {

const char* BlobRejectionReasonName(BlobRejectionReason reason) {
  switch (reason) {
    case BlobRejectionReason::kTouchesBorder: return "TOUCHES_BORDER";
    case BlobRejectionReason::kAreaMismatch: return "AREA_MISMATCH";
    case BlobRejectionReason::kShapeMismatch: return "SHAPE_MISMATCH";
    case BlobRejectionReason::kLowAgreement: return "LOW_AGREEMENT";
    case BlobRejectionReason::kOverLimit: return "OVER_LIMIT";
    case BlobRejectionReason::kTouchingParts: return "TOUCHING_PARTS";
    case BlobRejectionReason::kOverlappingParts: return "OVERLAPPING_PARTS";
    case BlobRejectionReason::kUnknownObject: return "UNKNOWN_OBJECT";
    default: return "UNSPECIFIED";
  }
}

const char* ImageVerdictName(ImageVerdict verdict) {
  switch (verdict) {
    case ImageVerdict::kPartsFound: return "PARTS_FOUND";
    case ImageVerdict::kTooDark: return "TOO_DARK";
    case ImageVerdict::kLowContrast: return "LOW_CONTRAST";
    case ImageVerdict::kNoPart: return "NO_PART";
    case ImageVerdict::kForegroundNotParts: return "FOREGROUND_NOT_PARTS";
    default: return "UNSPECIFIED";
  }
}

}  // namespace binpick
