#include "server/web_console_views.h"

#include <cmath>
#include <map>
#include <optional>
#include <vector>

#include <google/protobuf/util/time_util.h>

#include "absl/strings/str_cat.h"

namespace binpick::server {
namespace {

namespace v1 = binpick::v1;
using nlohmann::json;

constexpr int64_t kHourUs = int64_t{3600} * 1000000;

int64_t MicrosOf(std::chrono::system_clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::microseconds>(t.time_since_epoch()).count();
}

json PositionMm(const v1::Pose& pose) {
  json out = json::array();
  for (double v : pose.position_m()) out.push_back(1000.0 * v);
  return out;
}

json DetectionsJson(const v1::PlanPicksResponse& reply) {
  json out = json::array();
  for (const v1::Detection& d : reply.detections()) {
    out.push_back({{"id", d.id()}, {"score", d.score()}, {"mirrored", d.mirrored()},
                   {"inlier_fraction", d.inlier_fraction()}, {"p_value", d.p_value()},
                   {"position_mm", PositionMm(d.x_wo())}});
  }
  return out;
}

json GraspsJson(const v1::PlanPicksResponse& reply) {
  json out = json::array();
  for (const v1::Grasp& g : reply.grasps()) {
    out.push_back({{"rank", g.rank()}, {"detection_id", g.detection_id()}, {"grasp_point", g.grasp_point()},
                   {"score", g.score()}, {"tilt_deg", g.tilt_deg()}, {"wrist_yaw_deg", g.wrist_yaw_deg()},
                   {"clearance_mm", g.clearance_mm()}, {"position_mm", PositionMm(g.x_wt())}});
  }
  return out;
}

// Rejections grouped by reason (in order of first appearance), each group's first `listed` in full.
json RejectionGroupsJson(const v1::PlanPicksResponse& reply, int listed) {
  std::vector<std::string> order;
  std::map<std::string, json> groups;
  for (const v1::Rejection& r : reply.rejections()) {
    const std::string reason = v1::RejectionReason_Name(r.reason());
    auto [it, inserted] = groups.try_emplace(reason, json{{"reason", reason}, {"count", 0}, {"items", json::array()}});
    if (inserted) order.push_back(reason);
    json& group = it->second;
    group["count"] = group["count"].get<int>() + 1;
    if (static_cast<int>(group["items"].size()) < listed) {
      group["items"].push_back(
          {{"detection_id", r.detection_id()}, {"grasp_point", r.grasp_point()}, {"message", r.message()}});
    }
  }
  json out = json::array();
  for (const std::string& reason : order) out.push_back(std::move(groups[reason]));
  return out;
}

json OutcomeJson(const std::optional<RecordedOutcome>& outcome) {
  if (!outcome) return nullptr;
  return {{"grasp_point", outcome->grasp_point}, {"grasp_rank", outcome->grasp_rank},
          {"success", outcome->success}, {"reason", outcome->reason}, {"time_us", outcome->time_us}};
}

}  // namespace

json RecordedPickJson(const RecordedPick& pick, int rejections_listed_per_reason) {
  const v1::PlanPicksResponse& reply = pick.reply;
  return {{"id", pick.id},
          {"time_us", pick.time_us},
          {"input", pick.input},
          {"latency_s", pick.latency_s},
          {"status", v1::PickStatus_Name(reply.status())},
          {"frame", reply.frame()},
          {"part", reply.part()},
          {"gripper", reply.gripper()},
          {"has_picture", pick.debug_png_bytes > 0},
          {"detections", DetectionsJson(reply)},
          {"grasps", GraspsJson(reply)},
          {"rejection_count", reply.rejections_size()},
          {"rejections", RejectionGroupsJson(reply, rejections_listed_per_reason)},
          {"outcome", OutcomeJson(pick.outcome)}};
}

json WebConsoleViews::ServerHealth() const {
  const auto now = std::chrono::system_clock::now();
  json out = {{"uptime_s", std::chrono::duration<double>(now - s_.started).count()},
              {"schema_version", s_.repo->store()->schema_version()},
              {"record_picks_per_cell", s_.recorder->per_cell()},
              {"time_us", MicrosOf(now)}};
  if (s_.metrics != nullptr) {
    out["in_flight"] = s_.metrics->InFlightTotal();
    out["requests"] = s_.metrics->RequestsTotal();
  }
  return out;
}

absl::StatusOr<json> WebConsoleViews::Calibrations(const std::string& cell, int64_t now_us) const {
  json out = json::array();
  std::string token;
  do {
    absl::StatusOr<Page<v1::Calibration>> page = s_.repo->List<v1::Calibration>(cell, 1000, token, false);
    if (!page.ok()) return page.status();
    for (const v1::Calibration& c : page->items) {
      if (!c.active()) continue;
      const int64_t updated_us = google::protobuf::util::TimeUtil::TimestampToMicroseconds(c.update_time());
      out.push_back({{"name", c.name()}, {"kind", v1::CalibrationKind_Name(c.kind())}, {"rms_mm", c.rms_mm()},
                     {"age_s", 1e-6 * static_cast<double>(now_us - updated_us)}, {"revision", c.revision()}});
    }
    token = page->next_page_token;
  } while (!token.empty());
  return out;
}

absl::StatusOr<json> WebConsoleViews::Stats(const std::string& cell, int64_t since_us) const {
  absl::StatusOr<std::vector<store::PickOutcomeCount>> counts =
      s_.repo->store()->CountPickOutcomes(cell, since_us);
  if (!counts.ok()) return counts.status();
  json rows = json::array();
  int64_t attempts = 0, successes = 0;
  for (const store::PickOutcomeCount& c : *counts) {
    rows.push_back({{"part", c.part}, {"grasp_point", c.grasp_point}, {"attempts", c.attempts},
                    {"successes", c.successes}});
    attempts += c.attempts;
    successes += c.successes;
  }
  return json{{"attempts", attempts}, {"successes", successes}, {"grasp_points", rows}};
}

absl::StatusOr<json> WebConsoleViews::Drift(const std::string& cell, int64_t now_us) const {
  absl::StatusOr<std::optional<store::DriftVerdict>> verdict = s_.repo->store()->LastDriftVerdict(cell);
  if (!verdict.ok()) return verdict.status();
  if (!verdict->has_value()) return json(nullptr);
  const store::DriftVerdict& v = **verdict;
  return json{{"verdict", v.alarm ? "ALARM" : "OK"},
              {"calibration", v.calibration},
              {"calibration_revision", v.calibration_revision},
              {"translation_mm", v.translation_m * 1e3},
              {"rotation_deg", v.rotation_rad * 180.0 / M_PI},
              {"max_displacement_mm", v.max_displacement_m * 1e3},
              {"rms_mm", v.rms_m * 1e3},
              {"age_s", 1e-6 * static_cast<double>(now_us - v.time_us)}};
}

absl::StatusOr<json> WebConsoleViews::CellSummary(const v1::Cell& cell, int64_t now_us) const {
  const CellActivity activity = s_.recorder->Activity(cell.name());
  absl::StatusOr<json> last_hour = Stats(cell.name(), now_us - kHourUs);
  if (!last_hour.ok()) return last_hour.status();
  absl::StatusOr<json> calibrations = Calibrations(cell.name(), now_us);
  if (!calibrations.ok()) return calibrations.status();
  absl::StatusOr<json> drift = Drift(cell.name(), now_us);
  if (!drift.ok()) return drift.status();
  (*last_hour).erase("grasp_points");
  return json{{"name", cell.name()},
              {"display_name", cell.display_name()},
              {"last_pick_us", activity.last_pick_us},
              {"last_status", activity.last_status},
              {"plan_picks", activity.plan_picks},
              {"recorded", s_.recorder->Records(cell.name())},
              {"last_hour", *last_hour},
              {"calibrations", *calibrations},
              {"drift", *drift}};
}

absl::StatusOr<json> WebConsoleViews::Overview(const Principal& who) const {
  const int64_t now_us = MicrosOf(std::chrono::system_clock::now());
  json cells = json::array();
  if (who.kind == Principal::Kind::kCell) {
    absl::StatusOr<v1::Cell> cell = s_.repo->Get<v1::Cell>(who.cell, 0, false);
    if (!cell.ok()) return cell.status();
    absl::StatusOr<json> summary = CellSummary(*cell, now_us);
    if (!summary.ok()) return summary.status();
    cells.push_back(*std::move(summary));
  } else {
    std::string token;
    do {
      absl::StatusOr<Page<v1::Cell>> page = s_.repo->List<v1::Cell>("", 1000, token, false);
      if (!page.ok()) return page.status();
      for (const v1::Cell& cell : page->items) {
        absl::StatusOr<json> summary = CellSummary(cell, now_us);
        if (!summary.ok()) return summary.status();
        cells.push_back(*std::move(summary));
      }
      token = page->next_page_token;
    } while (!token.empty());
  }
  return json{{"server", ServerHealth()}, {"principal", who.ToString()}, {"cells", std::move(cells)}};
}

absl::StatusOr<json> WebConsoleViews::Cell(const Principal& who, const std::string& cell_name) const {
  if (absl::Status s = RequireCell(who, cell_name); !s.ok()) return s;
  absl::StatusOr<v1::Cell> cell = s_.repo->Get<v1::Cell>(cell_name, 0, false);
  if (!cell.ok()) return cell.status();
  const int64_t now_us = MicrosOf(std::chrono::system_clock::now());
  absl::StatusOr<json> summary = CellSummary(*cell, now_us);
  if (!summary.ok()) return summary.status();
  absl::StatusOr<json> stats = Stats(cell_name, 0);
  if (!stats.ok()) return stats.status();
  json picks = json::array();
  for (const RecordedPick& pick : s_.recorder->Picks(cell_name)) {
    picks.push_back(RecordedPickJson(pick, kRejectionsListedPerReason));
  }
  return json{{"server", ServerHealth()}, {"cell", *std::move(summary)}, {"stats", *std::move(stats)},
              {"picks", std::move(picks)}};
}

}  // namespace binpick::server
