#pragma once
// PickService: PlanPicks as a thin adapter: authorize, resolve the cell, part, gripper and calibration, decode the
// input, load the cached models, hand everything to the engine's PlanPicks (engine/pick/plan_picks.h, which
// makes every pick decision) and convert its answer back. ReportPickOutcome records what the robot saw (the
// engine's failure memory reads it back); GetPickStats counts. Every answered PlanPicks and outcome is counted in
// the runner's ServerMetrics and noted in the PickRecorder (the live cell page), when there are ones.
// Thread-safe; stateless but for caches.

#include <optional>
#include <string>

#include "binpick/v1/picks.grpc.pb.h"
#include "engine/common/stop_check.h"
#include "engine/pick/pick_request.h"
#include "engine/pick/pick_stage_clock.h"
#include "server/call_recorder.h"
#include "server/pick_model_cache.h"
#include "server/pick_recorder.h"
#include "server/resource_repository.h"
#include "server/rpc_runner.h"

namespace binpick::server {

struct PickInputs;  // the decoded input and cached models a PickRequest borrows (pick_service.cc)

class PickServiceImpl final : public binpick::v1::PickService::Service {
 public:
  // `recorder` (the cell page's ring; null: none) and `call_recorder` (binpickd --record: every answered PlanPicks
  // to disk for `binpick replay`; null: none) are borrowed for the service's lifetime.
  PickServiceImpl(const RpcRunner* rpc, const ResourceRepository* repo, PickRecorder* recorder = nullptr,
                  CallRecorder* call_recorder = nullptr)
      : rpc_(rpc), repo_(repo), recorder_(recorder), call_recorder_(call_recorder), models_(repo) {}
  grpc::Status PlanPicks(grpc::ServerContext* context, const binpick::v1::PlanPicksRequest* request,
                         binpick::v1::PlanPicksResponse* response) override;
  grpc::Status ReportPickOutcome(grpc::ServerContext* context, const binpick::v1::ReportPickOutcomeRequest* request,
                                 binpick::v1::ReportPickOutcomeResponse* response) override;
  grpc::Status GetPickStats(grpc::ServerContext* context, const binpick::v1::GetPickStatsRequest* request,
                            binpick::v1::PickStats* response) override;
  // The derived-model caches (their counters feed the metrics).
  const PickModelCache& models() const { return models_; }
  // binpickd --detection-budget-s: the 3D detector's budget per call, s (0 = BinDetectionBudgetS of the time left).
  void set_detection_budget_s(double seconds) { detection_budget_s_ = seconds; }

 private:
  // The resources one PlanPicks names (or the cell's defaults), as stored.
  struct Resolved {
    std::optional<binpick::v1::Cell> cell;
    binpick::v1::Part part;
    std::optional<binpick::v1::Gripper> gripper;
    std::optional<binpick::v1::Calibration> calibration;  // with a cell: HOMOGRAPHY (image) or sensor to world
  };

  absl::Status Plan(grpc::ServerContext* context, const Principal& who, const binpick::v1::PlanPicksRequest& request,
                    binpick::v1::PlanPicksResponse* response);
  // Counts an answered PlanPicks (metrics) and keeps it for the cell page (recorder); the debug picture leaves
  // the reply when only the recorder asked for it.
  void NoteAnswered(const binpick::v1::PlanPicksRequest& request, double latency_s,
                    binpick::v1::PlanPicksResponse* response) const;
  absl::StatusOr<Resolved> Resolve(const Principal& who, const binpick::v1::PlanPicksRequest& request) const;
  // Decode the image or cloud into `inputs`, load the models of the path and point `pick` at them; marks the
  // "decode" and "model" stages. `stop`: the call's deadline and cancellation, which a model build (a cache miss)
  // is waited for under (PickModelCache).
  absl::Status LoadImageInputs(const binpick::v1::PlanPicksRequest& request, const Resolved& resolved,
                               PickStageClock* clock, PickRequest* pick, PickInputs* inputs, const StopCheck& stop);
  absl::Status LoadCloudInputs(const binpick::v1::PlanPicksRequest& request, const Resolved& resolved,
                               PickStageClock* clock, PickRequest* pick, PickInputs* inputs, const StopCheck& stop);

  const RpcRunner* rpc_;
  const ResourceRepository* repo_;
  PickRecorder* recorder_;
  CallRecorder* call_recorder_;
  PickModelCache models_;
  double detection_budget_s_ = 0.0;
};

// The cell's active calibration of `kind`, or FailedPrecondition saying how to make one.
absl::StatusOr<binpick::v1::Calibration> ActiveCalibration(const ResourceRepository& repo, const std::string& cell,
                                                           binpick::v1::CalibrationKind kind);

}  // namespace binpick::server
