#include "engine/sim/conveyor_part_placement.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "absl/strings/str_cat.h"
#include "engine/geometry/angles.h"

namespace binpick {
namespace {

// One try: a random centre on the belt and a random yaw (and face); no value when the outline leaves the belt
// margin, cannot be projected, or comes within 4 px of a part placed before.
std::optional<PlacedConveyorPart> TryPlacePart(const PlanarShape& shape, bool allow_mirrored, const cv::Rect& belt,
                                               const cv::Matx33d& H_WI, const cv::Matx33d& H_IW,
                                               const std::vector<PlacedConveyorPart>& placed, std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const cv::Point2d c_I(belt.x + uni(rng) * belt.width, belt.y + uni(rng) * belt.height);
  absl::StatusOr<cv::Point2d> c_W = ApplyHomography(H_WI, c_I);
  if (!c_W.ok()) return std::nullopt;
  PlacedConveyorPart part;
  SyntheticPartTruth& truth = part.truth;
  truth.pose_W = PlanePose2d{c_W->x, c_W->y, WrapAngle((uni(rng) * 2.0 - 1.0) * kPi)};
  truth.mirrored = allow_mirrored && shape.chiral && uni(rng) < 0.5;
  const double c = std::cos(truth.pose_W.yaw_rad), s = std::sin(truth.pose_W.yaw_rad);
  bool inside = true;
  cv::Point2d lo(1e9, 1e9), hi(-1e9, -1e9);
  for (const auto& ring : shape.rings) {
    std::vector<cv::Point2d> ring_I;
    for (const cv::Point2d& p_O : ring) {
      const double y = truth.mirrored ? -p_O.y : p_O.y;
      const cv::Point2d p_W(c_W->x + c * p_O.x - s * y, c_W->y + s * p_O.x + c * y);
      absl::StatusOr<cv::Point2d> p_I = ApplyHomography(H_IW, p_W);
      if (!p_I.ok()) { inside = false; break; }
      ring_I.push_back(*p_I);
      lo = cv::Point2d(std::min(lo.x, p_I->x), std::min(lo.y, p_I->y));
      hi = cv::Point2d(std::max(hi.x, p_I->x), std::max(hi.y, p_I->y));
    }
    part.rings_I.push_back(std::move(ring_I));
  }
  const double margin = 4.0;
  if (!inside || lo.x < belt.x + margin || lo.y < belt.y + margin || hi.x > belt.br().x - 1 - margin ||
      hi.y > belt.br().y - 1 - margin) {
    return std::nullopt;
  }
  part.centre_I = 0.5 * (lo + hi);
  part.radius_px = 0.5 * cv::norm(hi - lo);
  bool overlaps = false;
  for (const PlacedConveyorPart& other : placed) {
    overlaps |= cv::norm(other.centre_I - part.centre_I) < other.radius_px + part.radius_px + 4.0;
  }
  if (overlaps) return std::nullopt;
  absl::StatusOr<ImagePose2d> pose_I = MapPlanePoseToImage(H_WI, truth.pose_W);
  if (!pose_I.ok()) return std::nullopt;
  truth.pose_I = *pose_I;
  return part;
}

}  // namespace

absl::StatusOr<std::vector<PlacedConveyorPart>> PlaceConveyorParts(const PlanarShape& shape, int num_parts,
                                                                   bool allow_mirrored, const cv::Rect& belt,
                                                                   const cv::Matx33d& H_WI, std::mt19937& rng) {
  const cv::Matx33d H_IW = H_WI.inv();
  std::vector<PlacedConveyorPart> placed;
  for (int n = 0; n < num_parts; ++n) {
    std::optional<PlacedConveyorPart> part;
    for (int attempt = 0; attempt < 200 && !part.has_value(); ++attempt) {
      part = TryPlacePart(shape, allow_mirrored, belt, H_WI, H_IW, placed, rng);
    }
    if (!part.has_value()) {
      return absl::InvalidArgumentError(absl::StrCat("could not place part ", n + 1, " of ", num_parts,
                                                     " on the belt without overlap"));
    }
    placed.push_back(std::move(*part));
  }
  return placed;
}

}  // namespace binpick
