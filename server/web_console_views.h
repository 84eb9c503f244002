#pragma once
// WebConsoleViews: the JSON documents the live cell page fetches (server/web_console.h serves them): the overview
// of the cells a principal may see and one cell's page (its recorded picks, calibrations and pick statistics).
// Read-only: store reads go through the reader pool, never behind a write. Thread-safe (everything it borrows is).

#include <chrono>
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "absl/status/statusor.h"
#include "server/auth.h"
#include "server/pick_recorder.h"
#include "server/resource_repository.h"
#include "server/server_metrics.h"

namespace binpick::server {

// Everything the page reads; all borrowed for the views' lifetime (metrics may be null).
struct WebConsoleSources {
  const ResourceRepository* repo = nullptr;
  const PickRecorder* recorder = nullptr;
  const ServerMetrics* metrics = nullptr;
  std::chrono::system_clock::time_point started = std::chrono::system_clock::now();
};

class WebConsoleViews {
 public:
  // Rejections of one reason listed in full per pick (the rest are counted).
  static constexpr int kRejectionsListedPerReason = 12;

  explicit WebConsoleViews(WebConsoleSources sources) : s_(sources) {}

  // {"server": {...}, "cells": [...]}: admin sees every cell, a cell token only its own.
  absl::StatusOr<nlohmann::json> Overview(const Principal& who) const;
  // One cell ("cells/x"): PermissionDenied for another cell's token, NotFound when it does not exist.
  absl::StatusOr<nlohmann::json> Cell(const Principal& who, const std::string& cell) const;

 private:
  nlohmann::json ServerHealth() const;
  absl::StatusOr<nlohmann::json> CellSummary(const binpick::v1::Cell& cell, int64_t now_us) const;
  absl::StatusOr<nlohmann::json> Calibrations(const std::string& cell, int64_t now_us) const;
  absl::StatusOr<nlohmann::json> Stats(const std::string& cell, int64_t since_us) const;
  // The cell's last drift verdict (Store::LastDriftVerdict) with its age, in mm and deg; null when none.
  absl::StatusOr<nlohmann::json> Drift(const std::string& cell, int64_t now_us) const;

  WebConsoleSources s_;
};

// One recorded pick as the page shows it: detections, grasps, rejections grouped by reason, the outcome.
nlohmann::json RecordedPickJson(const RecordedPick& pick, int rejections_listed_per_reason);

}  // namespace binpick::server
