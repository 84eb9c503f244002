#pragma once
// PickService: PlanPicks as a thin adapter: resolve cell/part/gripper/calibration, decode the input, run the
// engine (2D: PlanarPartDetector + grasp ranking), convert back. Thread-safe; stateless but for caches.

#include "binpick/v1/picks.grpc.pb.h"
#include "engine/grasp/gripper_collision_model.h"
#include "engine/recognition3d/part_model.h"
#include "server/derived_cache.h"
#include "server/planar_detector_cache.h"
#include "server/resource_repository.h"
#include "server/rpc_runner.h"

namespace binpick::server {

class PickStages;

class PickServiceImpl final : public binpick::v1::PickService::Service {
 public:
  PickServiceImpl(const RpcRunner* rpc, const ResourceRepository* repo) : rpc_(rpc), repo_(repo) {}
  grpc::Status PlanPicks(grpc::ServerContext* context, const binpick::v1::PlanPicksRequest* request,
                         binpick::v1::PlanPicksResponse* response) override;
  grpc::Status ReportPickOutcome(grpc::ServerContext* context, const binpick::v1::ReportPickOutcomeRequest* request,
                                 binpick::v1::ReportPickOutcomeResponse* response) override;
  grpc::Status GetPickStats(grpc::ServerContext* context, const binpick::v1::GetPickStatsRequest* request,
                            binpick::v1::PickStats* response) override;

  // A failed grasp is avoided for this long, within this distance of its TCP position (same part + grasp point).
  static constexpr int64_t kFailureMemoryUs = 10 * 60 * 1'000'000ll;
  static constexpr double kFailureRadiusM = 0.010;

 private:
  absl::Status Plan(grpc::ServerContext* context, const Principal& who, const binpick::v1::PlanPicksRequest& request,
                    binpick::v1::PlanPicksResponse* response);
  // The 3D path (cloud or depth image): recognition3d + grasp planner. cell, gripper, calibration may be null.
  absl::Status Plan3d(const binpick::v1::PlanPicksRequest& request, const binpick::v1::Cell* cell,
                      const binpick::v1::Part& part, const binpick::v1::Gripper* gripper,
                      const Eigen::Isometry3d& X_GT, const binpick::v1::Calibration* calibration,
                      int max_detections, PickStages& stages, binpick::v1::PlanPicksResponse* response);

  const RpcRunner* rpc_;
  const ResourceRepository* repo_;
  PlanarDetectorCache detectors_;
  DerivedCache<PartModel> part_models_;
  DerivedCache<TriangleMesh> part_meshes_;
  DerivedCache<GripperCollisionModel> gripper_models_;
};

// The cell's active calibration of `kind`, or FailedPrecondition saying how to make one.
absl::StatusOr<binpick::v1::Calibration> ActiveCalibration(const ResourceRepository& repo, const std::string& cell,
                                                           binpick::v1::CalibrationKind kind);

}  // namespace binpick::server
