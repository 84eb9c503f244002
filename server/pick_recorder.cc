#include "server/pick_recorder.h"

#include <utility>

namespace binpick::server {

PickRecorder::PickRecorder(int per_cell, std::set<std::string> cells)
    : per_cell_(per_cell < 0 ? 0 : per_cell), cells_(std::move(cells)) {}

bool PickRecorder::Records(const std::string& cell) const {
  return per_cell_ > 0 && !cell.empty() && (cells_.empty() || cells_.count(cell) > 0);
}

void PickRecorder::Record(RecordedPick pick) {
  if (pick.cell.empty()) return;  // no cell: no page to show it on
  std::lock_guard<std::mutex> lock(mu_);
  CellActivity& activity = activity_[pick.cell];
  activity.last_pick_us = pick.time_us;
  activity.last_status = binpick::v1::PickStatus_Name(pick.reply.status());
  ++activity.plan_picks;
  if (!Records(pick.cell)) return;
  pick.id = next_id_++;
  pick.reply.clear_debug_png();
  pick.debug_png_bytes = pick.debug_png.size();
  std::deque<RecordedPick>& ring = rings_[pick.cell];
  ring.push_back(std::move(pick));
  while (static_cast<int>(ring.size()) > per_cell_) ring.pop_front();
}

bool PickRecorder::JoinOutcome(const std::string& cell, const Eigen::Vector3d& p_WT, RecordedOutcome outcome) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = rings_.find(cell);
  if (it == rings_.end()) return false;
  for (auto pick = it->second.rbegin(); pick != it->second.rend(); ++pick) {
    for (const binpick::v1::Grasp& g : pick->reply.grasps()) {
      if (g.grasp_point() != outcome.grasp_point || g.x_wt().position_m_size() != 3) continue;
      const Eigen::Vector3d p_WT_offered(g.x_wt().position_m(0), g.x_wt().position_m(1), g.x_wt().position_m(2));
      if ((p_WT_offered - p_WT).norm() > kOutcomeMatchM) continue;
      outcome.grasp_rank = g.rank();
      pick->outcome = std::move(outcome);
      return true;
    }
  }
  return false;
}

std::vector<RecordedPick> PickRecorder::Picks(const std::string& cell, bool with_pictures) const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<RecordedPick> out;
  auto it = rings_.find(cell);
  if (it == rings_.end()) return out;
  for (auto pick = it->second.rbegin(); pick != it->second.rend(); ++pick) {
    out.push_back(RecordedPick{pick->id, pick->time_us, pick->cell, pick->input, pick->latency_s, pick->reply,
                               with_pictures ? pick->debug_png : std::string(), pick->outcome, pick->debug_png_bytes});
  }
  return out;
}

std::optional<std::string> PickRecorder::DebugPng(const std::string& cell, uint64_t id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = rings_.find(cell);
  if (it == rings_.end()) return std::nullopt;
  for (const RecordedPick& pick : it->second) {
    if (pick.id == id && !pick.debug_png.empty()) return pick.debug_png;
  }
  return std::nullopt;
}

CellActivity PickRecorder::Activity(const std::string& cell) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = activity_.find(cell);
  return it == activity_.end() ? CellActivity{} : it->second;
}

}  // namespace binpick::server
