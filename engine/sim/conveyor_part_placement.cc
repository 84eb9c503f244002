#include "engine/sim/conveyor_part_placement.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "engine/geometry/angles.h"
#include "engine/sim/planar_outline_gap.h"

namespace binpick {
namespace {

constexpr double kBeltMarginPx = 4.0;
constexpr double kDiscClearancePx = 4.0;
constexpr int kTries = 200;

struct BoundsI {
  cv::Point2d lo{1e9, 1e9}, hi{-1e9, -1e9};
};

BoundsI BoundsOf(const std::vector<std::vector<cv::Point2d>>& rings_I) {
  BoundsI b;
  for (const auto& ring : rings_I) {
    for (const cv::Point2d& p : ring) {
      b.lo = cv::Point2d(std::min(b.lo.x, p.x), std::min(b.lo.y, p.y));
      b.hi = cv::Point2d(std::max(b.hi.x, p.x), std::max(b.hi.y, p.y));
    }
  }
  return b;
}

cv::Point2d ToW(const PlanePose2d& pose_W, bool mirrored, const cv::Point2d& p_O) {
  const double c = std::cos(pose_W.yaw_rad), s = std::sin(pose_W.yaw_rad);
  const double y = mirrored ? -p_O.y : p_O.y;
  return {pose_W.x_m + c * p_O.x - s * y, pose_W.y_m + s * p_O.x + c * y};
}

// The part at pose_W projected into the image; nullopt when a vertex or O cannot be projected.
std::optional<PlacedConveyorPart> PosePart(const PlanarShape& shape, const PlanePose2d& pose_W, bool mirrored,
                                           const cv::Matx33d& H_WI, const cv::Matx33d& H_IW) {
  PlacedConveyorPart part;
  part.truth.pose_W = pose_W;
  part.truth.mirrored = mirrored;
  for (const auto& ring : shape.rings) {
    std::vector<cv::Point2d> ring_I;
    for (const cv::Point2d& p_O : ring) {
      absl::StatusOr<cv::Point2d> p_I = ApplyHomography(H_IW, ToW(pose_W, mirrored, p_O));
      if (!p_I.ok()) return std::nullopt;
      ring_I.push_back(*p_I);
    }
    part.rings_I.push_back(std::move(ring_I));
  }
  const BoundsI b = BoundsOf(part.rings_I);
  part.centre_I = 0.5 * (b.lo + b.hi);
  part.radius_px = 0.5 * cv::norm(b.hi - b.lo);
  absl::StatusOr<ImagePose2d> pose_I = MapPlanePoseToImage(H_WI, pose_W);
  if (!pose_I.ok()) return std::nullopt;
  part.truth.pose_I = *pose_I;
  part.truth.outline_W = ShapeOutlineW(shape, pose_W, mirrored);
  return part;
}

bool InsideBelt(const PlacedConveyorPart& part, const cv::Rect& belt) {
  const BoundsI b = BoundsOf(part.rings_I);
  return b.lo.x >= belt.x + kBeltMarginPx && b.lo.y >= belt.y + kBeltMarginPx &&
         b.hi.x <= belt.br().x - 1 - kBeltMarginPx && b.hi.y <= belt.br().y - 1 - kBeltMarginPx;
}

// The part's disc is kDiscClearancePx clear of every placed part's disc.
bool ClearOfOthers(const PlacedConveyorPart& part, const std::vector<PlacedConveyorPart>& placed) {
  for (const PlacedConveyorPart& other : placed) {
    if (cv::norm(other.centre_I - part.centre_I) < other.radius_px + part.radius_px + kDiscClearancePx) return false;
  }
  return true;
}

// A random centre on the belt, a random yaw and face (the draws of the seed experiment's placement, in order).
std::optional<PlacedConveyorPart> RandomPart(const PlanarShape& shape, bool allow_mirrored, const cv::Rect& belt,
                                             const cv::Matx33d& H_WI, const cv::Matx33d& H_IW, std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const cv::Point2d c_I(belt.x + uni(rng) * belt.width, belt.y + uni(rng) * belt.height);
  absl::StatusOr<cv::Point2d> c_W = ApplyHomography(H_WI, c_I);
  if (!c_W.ok()) return std::nullopt;
  const PlanePose2d pose_W{c_W->x, c_W->y, WrapAngle((uni(rng) * 2.0 - 1.0) * kPi)};
  const bool mirrored = allow_mirrored && shape.chiral && uni(rng) < 0.5;
  return PosePart(shape, pose_W, mirrored, H_WI, H_IW);
}

// One try of the seed experiment's placement: on the belt margin, apart from the parts placed before.
std::optional<PlacedConveyorPart> TryPlacePart(const PlanarShape& shape, bool allow_mirrored, const cv::Rect& belt,
                                               const cv::Matx33d& H_WI, const cv::Matx33d& H_IW,
                                               const std::vector<PlacedConveyorPart>& placed, std::mt19937& rng) {
  std::optional<PlacedConveyorPart> part = RandomPart(shape, allow_mirrored, belt, H_WI, H_IW, rng);
  if (!part.has_value() || !InsideBelt(*part, belt) || !ClearOfOthers(*part, placed)) return std::nullopt;
  return part;
}

// Centre of the outline's bounding box in W.
cv::Point2d BoxCentreW(const std::vector<cv::Point2d>& outline_W) {
  cv::Point2d lo(1e9, 1e9), hi(-1e9, -1e9);
  for (const cv::Point2d& p : outline_W) {
    lo = cv::Point2d(std::min(lo.x, p.x), std::min(lo.y, p.y));
    hi = cv::Point2d(std::max(hi.x, p.x), std::max(hi.y, p.y));
  }
  return 0.5 * (lo + hi);
}

// The partner's pose when its outline's box centre lies `s` metres from the anchor's along `dir`.
PlanePose2d PartnerPose(const PlanarShape& shape, const std::vector<cv::Point2d>& anchor_W, const cv::Point2d& dir,
                        double s, double yaw, bool mirrored) {
  const PlanePose2d at_origin{0.0, 0.0, yaw};
  const cv::Point2d offset = BoxCentreW(ShapeOutlineW(shape, at_origin, mirrored));
  const cv::Point2d c = BoxCentreW(anchor_W) + s * dir - offset;
  return PlanePose2d{c.x, c.y, yaw};
}

// Bisection on s in [lo, hi] for the smallest s where pred(s) holds (pred false at lo, true at hi), to 1e-6 m.
template <typename Pred>
double Bisect(double lo, double hi, Pred pred) {
  for (int i = 0; i < 40 && hi - lo > 1e-6; ++i) {
    const double mid = 0.5 * (lo + hi);
    (pred(mid) ? hi : lo) = mid;
  }
  return hi;
}

enum class PairKind { kTouching, kOverlapping };

// One try of a pair: an anchor apart from the others and a partner at the drawn gap (touching) or 60..90 % of the
// way in to contact (overlapping, the partner on top). Both on the belt margin, clear of the parts placed before.
std::optional<std::pair<PlacedConveyorPart, PlacedConveyorPart>> TryPlacePair(
    const PlanarShape& shape, PairKind kind, const ConveyorConditions& cond, bool allow_mirrored,
    const cv::Rect& belt, const cv::Matx33d& H_WI, const cv::Matx33d& H_IW,
    const std::vector<PlacedConveyorPart>& placed, std::mt19937& rng) {
  std::optional<PlacedConveyorPart> anchor = TryPlacePart(shape, allow_mirrored, belt, H_WI, H_IW, placed, rng);
  if (!anchor.has_value()) return std::nullopt;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double yaw = WrapAngle((uni(rng) * 2.0 - 1.0) * kPi);
  const bool mirrored = allow_mirrored && shape.chiral && uni(rng) < 0.5;
  const double dir_angle = uni(rng) * 2.0 * kPi;
  const cv::Point2d dir(std::cos(dir_angle), std::sin(dir_angle));
  const double draw = uni(rng);
  const std::vector<cv::Point2d>& a_W = anchor->truth.outline_W;
  const auto outline_at = [&](double s) {
    return ShapeOutlineW(shape, PartnerPose(shape, a_W, dir, s, yaw, mirrored), mirrored);
  };
  const double far = 4.0 * cv::norm(a_W[0] - BoxCentreW(a_W)) + 0.01;
  if (!OutlinesOverlap(a_W, outline_at(1e-4))) return std::nullopt;
  const double contact = Bisect(1e-4, far, [&](double s) { return !OutlinesOverlap(a_W, outline_at(s)); });
  double s = contact;
  if (kind == PairKind::kOverlapping) {
    s = contact * (0.6 + 0.3 * draw);
    if (!OutlinesOverlap(a_W, outline_at(s))) return std::nullopt;
  } else if (!cond.contact) {
    const double gap = draw * cond.max_touch_gap_m;
    s = Bisect(contact, far, [&](double t) { return OutlineGapM(a_W, outline_at(t)) >= gap; });
    if (std::abs(OutlineGapM(a_W, outline_at(s)) - gap) > 1e-5) return std::nullopt;
  }
  std::optional<PlacedConveyorPart> partner =
      PosePart(shape, PartnerPose(shape, a_W, dir, s, yaw, mirrored), mirrored, H_WI, H_IW);
  if (!partner.has_value() || !InsideBelt(*partner, belt) || !ClearOfOthers(*partner, placed)) return std::nullopt;
  const double gap_m = OutlineGapM(a_W, partner->truth.outline_W);
  for (PlacedConveyorPart* p : {&*anchor, &*partner}) {
    p->truth.gap_to_neighbour_m = gap_m;
    p->truth.overlapped = kind == PairKind::kOverlapping;
  }
  partner->truth.on_top = kind == PairKind::kOverlapping;
  return std::make_pair(std::move(*anchor), std::move(*partner));
}

// One try of a part cut by the belt's left or right end (the image border along the belt): 20..80 % of its
// width inside, on the belt margin vertically, clear of the parts placed before.
std::optional<PlacedConveyorPart> TryPlaceCutPart(const PlanarShape& shape, bool allow_mirrored, const cv::Rect& belt,
                                                  const cv::Matx33d& H_WI, const cv::Matx33d& H_IW,
                                                  const std::vector<PlacedConveyorPart>& placed, std::mt19937& rng) {
  std::optional<PlacedConveyorPart> part = RandomPart(shape, allow_mirrored, belt, H_WI, H_IW, rng);
  if (!part.has_value()) return std::nullopt;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const bool left = uni(rng) < 0.5;
  const double inside = 0.2 + 0.6 * uni(rng);
  const BoundsI b = BoundsOf(part->rings_I);
  const double width = b.hi.x - b.lo.x;
  const double shift_px = left ? belt.x - (b.lo.x + (1.0 - inside) * width) : belt.br().x - (b.lo.x + inside * width);
  absl::StatusOr<cv::Point2d> c_W = ApplyHomography(H_WI, part->truth.pose_I.p_I + cv::Point2d(shift_px, 0.0));
  if (!c_W.ok()) return std::nullopt;
  const PlanePose2d pose_W{c_W->x, c_W->y, part->truth.pose_W.yaw_rad};
  part = PosePart(shape, pose_W, part->truth.mirrored, H_WI, H_IW);
  if (!part.has_value() || !ClearOfOthers(*part, placed)) return std::nullopt;
  const BoundsI cut = BoundsOf(part->rings_I);
  const bool crosses = cut.lo.x < belt.x - 0.5 || cut.hi.x > belt.br().x - 0.5;
  const bool in_rows = cut.lo.y >= belt.y + kBeltMarginPx && cut.hi.y <= belt.br().y - 1 - kBeltMarginPx;
  if (!crosses || !in_rows || cut.hi.x < belt.x + 2 || cut.lo.x > belt.br().x - 2) return std::nullopt;
  part->truth.cut_by_border = true;
  return part;
}

absl::Status PlacementError(const char* what, int n, int of) {
  return absl::InvalidArgumentError(absl::StrCat("could not place ", what, " ", n + 1, " of ", of,
                                                 " on the belt without overlap"));
}

}  // namespace

std::vector<cv::Point2d> ShapeOutlineW(const PlanarShape& shape, const PlanePose2d& pose_W, bool mirrored) {
  std::vector<cv::Point2d> out;
  if (shape.rings.empty()) return out;
  for (const cv::Point2d& p_O : shape.rings[0]) out.push_back(ToW(pose_W, mirrored, p_O));
  return out;
}

absl::StatusOr<std::vector<PlacedConveyorPart>> PlaceConveyorParts(const PlanarShape& shape, int num_parts,
                                                                   bool allow_mirrored, const cv::Rect& belt,
                                                                   const cv::Matx33d& H_WI, std::mt19937& rng) {
  const cv::Matx33d H_IW = H_WI.inv();
  std::vector<PlacedConveyorPart> placed;
  for (int n = 0; n < num_parts; ++n) {
    std::optional<PlacedConveyorPart> part;
    for (int attempt = 0; attempt < kTries && !part.has_value(); ++attempt) {
      part = TryPlacePart(shape, allow_mirrored, belt, H_WI, H_IW, placed, rng);
    }
    if (!part.has_value()) return PlacementError("part", n, num_parts);
    placed.push_back(std::move(*part));
  }
  return placed;
}

absl::Status PlaceConveyorConditions(const PlanarShape& shape, const ConveyorConditions& conditions,
                                     bool allow_mirrored, const cv::Rect& belt, const cv::Matx33d& H_WI,
                                     std::mt19937& rng, std::vector<PlacedConveyorPart>* placed) {
  const cv::Matx33d H_IW = H_WI.inv();
  const auto place_pairs = [&](PairKind kind, int count) -> absl::Status {
    for (int n = 0; n < count; ++n) {
      std::optional<std::pair<PlacedConveyorPart, PlacedConveyorPart>> pair;
      for (int attempt = 0; attempt < kTries && !pair.has_value(); ++attempt) {
        pair = TryPlacePair(shape, kind, conditions, allow_mirrored, belt, H_WI, H_IW, *placed, rng);
      }
      if (!pair.has_value()) return PlacementError("pair", n, count);
      const int first = static_cast<int>(placed->size());
      pair->first.truth.neighbour = first + 1;
      pair->second.truth.neighbour = first;
      placed->push_back(std::move(pair->first));
      placed->push_back(std::move(pair->second));
    }
    return absl::OkStatus();
  };
  if (absl::Status s = place_pairs(PairKind::kTouching, conditions.touching_pairs); !s.ok()) return s;
  if (absl::Status s = place_pairs(PairKind::kOverlapping, conditions.overlapping_pairs); !s.ok()) return s;
  for (int n = 0; n < conditions.cut_parts; ++n) {
    std::optional<PlacedConveyorPart> part;
    for (int attempt = 0; attempt < kTries && !part.has_value(); ++attempt) {
      part = TryPlaceCutPart(shape, allow_mirrored, belt, H_WI, H_IW, *placed, rng);
    }
    if (!part.has_value()) return PlacementError("cut part", n, conditions.cut_parts);
    placed->push_back(std::move(*part));
  }
  return absl::OkStatus();
}

}  // namespace binpick
