#include "clients/cpp/replay_diff.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace binpick::client {
namespace {

namespace v1 = binpick::v1;

constexpr double kInf = std::numeric_limits<double>::infinity();

struct PoseDelta {
  double mm = 0, deg = 0;
};

// How far apart two poses of the same frame are: position in mm, rotation angle in degrees (q and -q alike).
// Both unset: 0; one unset: infinitely far.
PoseDelta Delta(const v1::Pose& a, const v1::Pose& b) {
  const bool has_a = a.position_m_size() == 3, has_b = b.position_m_size() == 3;
  if (!has_a || !has_b) return has_a == has_b ? PoseDelta{} : PoseDelta{kInf, kInf};
  double d2 = 0;
  for (int i = 0; i < 3; ++i) d2 += (a.position_m(i) - b.position_m(i)) * (a.position_m(i) - b.position_m(i));
  PoseDelta delta{1000.0 * std::sqrt(d2), 0.0};
  if (a.quaternion_wxyz_size() == 4 && b.quaternion_wxyz_size() == 4) {
    double dot = 0, na = 0, nb = 0;
    for (int i = 0; i < 4; ++i) {
      dot += a.quaternion_wxyz(i) * b.quaternion_wxyz(i);
      na += a.quaternion_wxyz(i) * a.quaternion_wxyz(i);
      nb += b.quaternion_wxyz(i) * b.quaternion_wxyz(i);
    }
    const double c = std::min(1.0, std::abs(dot) / std::sqrt(na * nb));
    delta.deg = 2.0 * std::acos(c) * 180.0 / M_PI;
  }
  return delta;
}

std::string PositionMm(const v1::Pose& pose) {
  if (pose.position_m_size() != 3) return "[no pose]";
  return absl::StrFormat("[%.1f, %.1f, %.1f] mm", 1000 * pose.position_m(0), 1000 * pose.position_m(1),
                         1000 * pose.position_m(2));
}

bool Beyond(const PoseDelta& d, const ReplayTolerance& t) { return d.mm > t.position_mm || d.deg > t.rotation_deg; }

// Pairs old items with new ones, nearest first, each at most once; `delta` is nullopt for items that can never be
// the same (another grasp point).
std::vector<std::pair<int, int>> PairNearest(int n_old, int n_new,
                                             const std::function<std::optional<PoseDelta>(int, int)>& delta,
                                             double match_mm) {
  std::vector<std::pair<double, std::pair<int, int>>> candidates;
  for (int i = 0; i < n_old; ++i) {
    for (int j = 0; j < n_new; ++j) {
      const std::optional<PoseDelta> d = delta(i, j);
      if (d && d->mm <= match_mm) candidates.push_back({d->mm + 1e-6 * d->deg, {i, j}});
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<bool> old_used(n_old, false), new_used(n_new, false);
  std::vector<std::pair<int, int>> pairs;
  for (const auto& [distance, ij] : candidates) {
    if (old_used[ij.first] || new_used[ij.second]) continue;
    old_used[ij.first] = new_used[ij.second] = true;
    pairs.push_back(ij);
  }
  return pairs;
}

// Indexes in [0, n) not named by pairs' `first` (side 0) or `second` (side 1).
std::vector<int> Unpaired(int n, const std::vector<std::pair<int, int>>& pairs, bool second) {
  std::vector<bool> used(n, false);
  for (const auto& p : pairs) used[second ? p.second : p.first] = true;
  std::vector<int> out;
  for (int i = 0; i < n; ++i) {
    if (!used[i]) out.push_back(i);
  }
  return out;
}

void CompareDetections(const v1::PlanPicksResponse& was, const v1::PlanPicksResponse& now,
                       const ReplayTolerance& t, ReplayDiff* diff) {
  const auto pairs = PairNearest(
      was.detections_size(), now.detections_size(),
      [&](int i, int j) { return std::optional<PoseDelta>(Delta(was.detections(i).x_wo(), now.detections(j).x_wo())); },
      t.match_distance_mm);
  for (const auto& [i, j] : pairs) {
    const PoseDelta d = Delta(was.detections(i).x_wo(), now.detections(j).x_wo());
    if (!Beyond(d, t)) continue;
    ++diff->detections_moved;
    diff->changes.push_back(absl::StrFormat("detection %d moved %.2f mm, %.2f deg (now detection %d): %s -> %s",
                                            was.detections(i).id(), d.mm, d.deg, now.detections(j).id(),
                                            PositionMm(was.detections(i).x_wo()), PositionMm(now.detections(j).x_wo())));
  }
  for (int i : Unpaired(was.detections_size(), pairs, false)) {
    ++diff->detections_removed;
    diff->changes.push_back(absl::StrFormat("detection %d removed (was at %s, score %.3f)", was.detections(i).id(),
                                            PositionMm(was.detections(i).x_wo()), was.detections(i).score()));
  }
  for (int j : Unpaired(now.detections_size(), pairs, true)) {
    ++diff->detections_added;
    diff->changes.push_back(absl::StrFormat("detection %d added at %s (score %.3f)", now.detections(j).id(),
                                            PositionMm(now.detections(j).x_wo()), now.detections(j).score()));
  }
}

void CompareGrasps(const v1::PlanPicksResponse& was, const v1::PlanPicksResponse& now, const ReplayTolerance& t,
                   ReplayDiff* diff) {
  const auto pairs = PairNearest(
      was.grasps_size(), now.grasps_size(),
      [&](int i, int j) -> std::optional<PoseDelta> {
        if (was.grasps(i).grasp_point() != now.grasps(j).grasp_point()) return std::nullopt;
        return Delta(was.grasps(i).x_wt(), now.grasps(j).x_wt());
      },
      t.match_distance_mm);
  for (const auto& [i, j] : pairs) {
    const v1::Grasp& a = was.grasps(i);
    const v1::Grasp& b = now.grasps(j);
    const PoseDelta d = Delta(a.x_wt(), b.x_wt());
    if (Beyond(d, t)) {
      ++diff->grasps_moved;
      diff->changes.push_back(absl::StrFormat("grasp rank %d %s moved %.2f mm, %.2f deg (now rank %d): X_WT %s -> %s",
                                              a.rank(), a.grasp_point(), d.mm, d.deg, b.rank(),
                                              PositionMm(a.x_wt()), PositionMm(b.x_wt())));
    } else if (a.rank() != b.rank()) {
      ++diff->grasps_reranked;
      diff->changes.push_back(absl::StrFormat("grasp %s at %s rank %d -> %d", a.grasp_point(), PositionMm(a.x_wt()),
                                              a.rank(), b.rank()));
    }
  }
  for (int i : Unpaired(was.grasps_size(), pairs, false)) {
    ++diff->grasps_removed;
    diff->changes.push_back(absl::StrFormat("grasp rank %d %s removed (was X_WT %s)", was.grasps(i).rank(),
                                            was.grasps(i).grasp_point(), PositionMm(was.grasps(i).x_wt())));
  }
  for (int j : Unpaired(now.grasps_size(), pairs, true)) {
    ++diff->grasps_added;
    diff->changes.push_back(absl::StrFormat("grasp %s added at rank %d (X_WT %s)", now.grasps(j).grasp_point(),
                                            now.grasps(j).rank(), PositionMm(now.grasps(j).x_wt())));
  }
}

std::map<std::string, int> RejectionCounts(const v1::PlanPicksResponse& reply) {
  std::map<std::string, int> counts;
  for (const v1::Rejection& r : reply.rejections()) ++counts[v1::RejectionReason_Name(r.reason())];
  return counts;
}

// Revisions of the resources that answered, rejection counts, and the failure memory of the recording server.
void AddNotes(const v1::PlanPicksResponse& was, const v1::PlanPicksResponse& now, ReplayDiff* diff) {
  const std::pair<std::pair<std::string, int64_t>, std::pair<std::string, int64_t>> resources[] = {
      {{was.part(), was.part_revision()}, {now.part(), now.part_revision()}},
      {{was.gripper(), was.gripper_revision()}, {now.gripper(), now.gripper_revision()}},
      {{was.calibration(), was.calibration_revision()}, {now.calibration(), now.calibration_revision()}}};
  for (const auto& [a, b] : resources) {
    if (a != b) {
      diff->notes.push_back(absl::StrCat("answered by ", a.first, " revision ", a.second, " then, ", b.first,
                                         " revision ", b.second, " now"));
    }
  }
  const std::map<std::string, int> ra = RejectionCounts(was), rb = RejectionCounts(now);
  if (ra != rb) {
    std::string line = "rejections:";
    std::map<std::string, std::pair<int, int>> both;
    for (const auto& [k, v] : ra) both[k].first = v;
    for (const auto& [k, v] : rb) both[k].second = v;
    for (const auto& [k, v] : both) {
      if (v.first != v.second) absl::StrAppend(&line, " ", k, " ", v.first, " -> ", v.second);
    }
    diff->notes.push_back(line);
  }
  if (const auto it = ra.find("REJECTION_REASON_RECENTLY_FAILED"); it != ra.end()) {
    diff->notes.push_back(absl::StrCat("the recorded reply avoided ", it->second,
                                       " recently failed grasp(s): the failure memory of the recording server "
                                       "shaped it (ReportPickOutcome), a replay later or elsewhere does not have it"));
  }
}

double StageMs(const v1::PlanPicksResponse& reply) {
  double ms = 0;
  for (const v1::StageTiming& t : reply.timings()) ms += t.duration().seconds() * 1e3 + t.duration().nanos() * 1e-6;
  return ms;
}

std::string CodeName(int code) { return absl::StatusCodeToString(static_cast<absl::StatusCode>(code)); }

}  // namespace

ReplayDiff CompareReplay(const v1::RecordedPlanPicks& recorded, int code, const std::string& message,
                         const v1::PlanPicksResponse& now, const ReplayTolerance& tolerance) {
  ReplayDiff diff;
  const v1::PlanPicksResponse& was = recorded.response();
  diff.old_ms = recorded.status_code() == 0 ? StageMs(was) : 0;
  diff.new_ms = code == 0 ? StageMs(now) : 0;
  if (recorded.status_code() != code) {
    diff.status_changed = true;
    diff.changes.push_back(absl::StrCat("gRPC status ", CodeName(recorded.status_code()), " -> ", CodeName(code),
                                        code != 0 ? ": " + message : ""));
    return diff;
  }
  if (code != 0) {
    if (recorded.status_message() != message) {
      diff.notes.push_back(absl::StrCat("message was '", recorded.status_message(), "', now '", message, "'"));
    }
    return diff;
  }
  if (was.status() != now.status()) {
    diff.status_changed = true;
    diff.changes.push_back(absl::StrCat("status ", v1::PickStatus_Name(was.status()), " -> ",
                                        v1::PickStatus_Name(now.status())));
  }
  if (was.frame() != now.frame()) diff.changes.push_back(absl::StrCat("frame ", was.frame(), " -> ", now.frame()));
  CompareDetections(was, now, tolerance, &diff);
  CompareGrasps(was, now, tolerance, &diff);
  AddNotes(was, now, &diff);
  return diff;
}

}  // namespace binpick::client
