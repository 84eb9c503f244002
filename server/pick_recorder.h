#pragma once
// PickRecorder: what the live cell page shows. For every cell it keeps the time and status of its last PlanPicks
// (a few bytes per cell; cells are bounded by the catalog). For the cells it records (binpickd
// --record-picks-per-cell N, optionally narrowed by --record-cells) it also keeps the last N replies in a ring
// with their debug pictures (PNG bytes, in memory only) and joins each ReportPickOutcome to the recorded grasp it
// executed (same grasp point, TCP within kOutcomeMatchM). Memory: at most N x (reply + picture) per recorded cell.
// Thread-safe (one mutex; every call copies in or out, none holds it while the caller works).

#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "binpick/v1/picks.pb.h"

namespace binpick::server {

// An executed grasp as ReportPickOutcome told it, joined to a recorded pick.
struct RecordedOutcome {
  std::string grasp_point;
  int grasp_rank = 0;  // rank of the recorded grasp it matched
  bool success = false;
  std::string reason;
  int64_t time_us = 0;
};

struct RecordedPick {
  uint64_t id = 0;     // unique in this process, ascending
  int64_t time_us = 0;  // Unix epoch
  std::string cell;     // "cells/x"
  std::string input;    // "image", "depth_image" or "cloud"
  double latency_s = 0;
  binpick::v1::PlanPicksResponse reply;  // debug_png cleared: it is `debug_png` below
  std::string debug_png;       // empty in copies made without pictures
  std::optional<RecordedOutcome> outcome;
  size_t debug_png_bytes = 0;  // size of the kept picture (0: none), set by Record
};

// The last PlanPicks of a cell (kept for every cell, recorded or not).
struct CellActivity {
  int64_t last_pick_us = 0;
  std::string last_status;
  int64_t plan_picks = 0;  // answered since start
};

class PickRecorder {
 public:
  // A reported TCP this close (metres) to a recorded grasp's X_WT, with the same grasp point, is that grasp.
  static constexpr double kOutcomeMatchM = 0.002;

  // `per_cell` 0: nothing recorded (activity only). `cells` empty: every cell is recorded; else only those.
  PickRecorder(int per_cell, std::set<std::string> cells);

  // True when `cell`'s replies are kept (PickService then asks the engine for the debug picture).
  bool Records(const std::string& cell) const;
  int per_cell() const { return per_cell_; }
  // Notes the cell's activity and, when it is recorded, keeps `pick` (the oldest of a full ring is dropped).
  void Record(RecordedPick pick);
  // Joins an outcome to the newest recorded pick of `cell` with a grasp at `grasp_point` and `p_WT` (metres).
  // False when none matches (the outcome is still in the store; the page just cannot show it next to a pick).
  bool JoinOutcome(const std::string& cell, const Eigen::Vector3d& p_WT, RecordedOutcome outcome);

  // The cell's recorded picks, newest first (copies, without pictures when `with_pictures` is false).
  std::vector<RecordedPick> Picks(const std::string& cell, bool with_pictures = false) const;
  // One recorded picture; nullopt when the pick is gone (ring moved on) or had none.
  std::optional<std::string> DebugPng(const std::string& cell, uint64_t id) const;
  CellActivity Activity(const std::string& cell) const;

 private:
  const int per_cell_;
  const std::set<std::string> cells_;
  mutable std::mutex mu_;
  uint64_t next_id_ = 1;
  std::map<std::string, std::deque<RecordedPick>> rings_;  // newest at the back
  std::map<std::string, CellActivity> activity_;
};

}  // namespace binpick::server
