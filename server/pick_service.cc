#include "server/pick_service.h"

#include <chrono>
#include <memory>
#include <vector>

#include "absl/strings/str_cat.h"
#include "engine/pick/belt_pick_planner.h"
#include "engine/pick/plan_picks.h"
#include "server/pick_convert.h"
#include "server/proto_convert.h"
#include "server/resource_validation.h"
#include "server/sensor_to_world_mapping.h"

namespace binpick::server {

// What a PickRequest borrows: the decoded input and the cached models, alive until PlanPicks returns.
struct PickInputs {
  cv::Mat gray;
  std::optional<DecodedCloud> cloud;
  std::shared_ptr<const PlanarPartDetector> detector;
  std::shared_ptr<const TriangleMesh> mesh_O;
  std::shared_ptr<const PartModel> model;
  std::shared_ptr<const GripperCollisionModel> gripper;
};

namespace {

namespace v1 = binpick::v1;

int64_t NowMicros() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch()).count();
}

// The reply's header: which resources answered, with their revisions.
void SetReplyHeader(const v1::Part& part, const v1::Gripper* gripper, const v1::Calibration* calibration,
                    v1::PlanPicksResponse* response) {
  if (gripper != nullptr) {
    response->set_gripper(gripper->name());
    response->set_gripper_revision(gripper->revision());
  }
  if (calibration != nullptr) {
    response->set_calibration(calibration->name());
    response->set_calibration_revision(calibration->revision());
  }
  response->set_part(part.name());
  response->set_part_revision(part.revision());
}

// The outcome a report states: `outcome` when set (and `success` agreeing with it), else `success`.
absl::StatusOr<store::PickOutcome> OutcomeOf(const v1::ReportPickOutcomeRequest& request) {
  store::PickOutcome outcome;
  switch (request.outcome()) {
    case v1::PICK_OUTCOME_UNSPECIFIED:
      outcome.success = request.success();
      return outcome;
    case v1::PICK_OUTCOME_SUCCEEDED:
      outcome.success = true;
      return outcome;
    case v1::PICK_OUTCOME_FAILED:
    case v1::PICK_OUTCOME_NOT_ATTEMPTED:
      if (request.success()) {
        return absl::InvalidArgumentError(absl::StrCat("success is set but outcome is ",
                                                       v1::PickOutcome_Name(request.outcome()), ": give one of them"));
      }
      outcome.attempted = request.outcome() == v1::PICK_OUTCOME_FAILED;
      if (!outcome.attempted && request.reason().empty()) {
        return absl::InvalidArgumentError("a NOT_ATTEMPTED outcome needs its reason (why the move was refused)");
      }
      return outcome;
    default:
      return absl::InvalidArgumentError(absl::StrCat("outcome ", request.outcome(), " is not a PickOutcome"));
  }
}

// InvalidArgument unless `id` (ReportPickOutcomeRequest.report_id) is empty or 1..128 printable ASCII characters.
absl::Status CheckReportId(const std::string& id) {
  constexpr size_t kMaxReportIdChars = 128;
  if (id.size() > kMaxReportIdChars) {
    return absl::InvalidArgumentError(
        absl::StrCat("report_id has ", id.size(), " characters; at most ", kMaxReportIdChars));
  }
  for (const char c : id) {
    if (c < 0x21 || c > 0x7e) {
      return absl::InvalidArgumentError("report_id must be printable ASCII without spaces (e.g. a UUID)");
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<v1::Calibration> ActiveCalibration(const ResourceRepository& repo, const std::string& cell,
                                                  v1::CalibrationKind kind) {
  std::string token;
  do {
    absl::StatusOr<Page<v1::Calibration>> page = repo.List<v1::Calibration>(cell, 1000, token, true);
    if (!page.ok()) return page.status();
    for (v1::Calibration& c : page->items) {
      if (c.active() && c.kind() == kind) return std::move(c);
    }
    token = page->next_page_token;
  } while (!token.empty());
  return absl::FailedPreconditionError(absl::StrCat(
      cell, " has no active ", v1::CalibrationKind_Name(kind), " calibration: ",
      kind == v1::CALIBRATION_KIND_HOMOGRAPHY ? "run 'binpick calibrate homography --cell ... --pairs pairs.csv'"
                                              : "create one with binpick calibrations create"));
}

grpc::Status PickServiceImpl::PlanPicks(grpc::ServerContext* context, const v1::PlanPicksRequest* request,
                                        v1::PlanPicksResponse* response) {
  const std::chrono::steady_clock::time_point t_start = std::chrono::steady_clock::now();
  grpc::Status status = rpc_->RunLimited(context, "PlanPicks", request->cell(), [&](const Principal& who) {
    const auto start = std::chrono::steady_clock::now();
    absl::Status planned = Plan(context, who, *request, response);
    if (planned.ok()) {
      NoteAnswered(*request, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
                   response);
    }
    return planned;
  });
  if (call_recorder_ != nullptr) {
    call_recorder_->Record(*request, status, *response, std::chrono::steady_clock::now() - t_start);
  }
  return status;
}

void PickServiceImpl::NoteAnswered(const v1::PlanPicksRequest& request, double latency_s,
                                   v1::PlanPicksResponse* response) const {
  if (ServerMetrics* metrics = rpc_->metrics(); metrics != nullptr) {
    PlanPicksFigures figures;
    figures.cell = request.cell();
    figures.status = v1::PickStatus_Name(response->status());
    figures.detections = response->detections_size();
    figures.grasps = response->grasps_size();
    for (const v1::Rejection& r : response->rejections()) {
      figures.rejection_reasons.push_back(v1::RejectionReason_Name(r.reason()));
    }
    for (const v1::StageTiming& t : response->timings()) {
      figures.stages.emplace_back(t.stage(), t.duration().seconds() + 1e-9 * t.duration().nanos());
    }
    metrics->ObservePlanPicks(figures);
  }
  if (recorder_ == nullptr) return;
  RecordedPick pick;
  pick.time_us = NowMicros();
  pick.cell = request.cell();
  pick.input = request.input_case() == v1::PlanPicksRequest::kImage         ? "image"
               : request.input_case() == v1::PlanPicksRequest::kDepthImage ? "depth_image"
                                                                           : "cloud";
  pick.latency_s = latency_s;
  if (recorder_->Records(request.cell())) {
    // The reply is copied without its picture, which the ring keeps once, in pick.debug_png.
    std::string png = std::move(*response->mutable_debug_png());
    response->clear_debug_png();
    pick.reply = *response;
    if (request.debug_png()) {
      pick.debug_png = png;  // the client asked for it: it stays in the reply
      response->set_debug_png(std::move(png));
    } else {
      pick.debug_png = std::move(png);  // rendered for the console only
    }
  } else {
    pick.reply.set_status(response->status());
  }
  recorder_->Record(std::move(pick));
}

absl::StatusOr<PickServiceImpl::Resolved> PickServiceImpl::Resolve(const Principal& who,
                                                                   const v1::PlanPicksRequest& request) const {
  Resolved out;
  if (!request.cell().empty()) {
    if (absl::StatusOr<std::string> id = IdOf(request.cell(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, request.cell()); !s.ok()) return s;
    absl::StatusOr<v1::Cell> cell = repo_->Get<v1::Cell>(request.cell(), 0, false);
    if (!cell.ok()) return cell.status();
    out.cell = std::move(*cell);
  }
  const std::string part_name = !request.part().empty() ? request.part() : out.cell ? out.cell->default_part() : "";
  if (part_name.empty()) {
    return absl::InvalidArgumentError(out.cell ? absl::StrCat("name a part: the request has none and ",
                                                              out.cell->name(), " has no default_part")
                                               : std::string("name a part"));
  }
  absl::StatusOr<v1::Part> part = repo_->Get<v1::Part>(part_name, 0, false);
  if (!part.ok()) return part.status();
  out.part = std::move(*part);
  const std::string gripper_name =
      !request.gripper().empty() ? request.gripper() : out.cell ? out.cell->default_gripper() : "";
  if (!gripper_name.empty()) {
    absl::StatusOr<v1::Gripper> gripper = repo_->Get<v1::Gripper>(gripper_name, 0, false);
    if (!gripper.ok()) return gripper.status();
    out.gripper = std::move(*gripper);
  }
  if (out.cell) {
    // Images need the cell's homography; clouds its sensor-to-world calibration (rigid or the newer PER_AREA).
    absl::StatusOr<v1::Calibration> calibration =
        request.input_case() == v1::PlanPicksRequest::kImage
            ? ActiveCalibration(*repo_, out.cell->name(), v1::CALIBRATION_KIND_HOMOGRAPHY)
            : ActiveSensorToWorldCalibration(*repo_, out.cell->name());
    if (!calibration.ok()) return calibration.status();
    out.calibration = std::move(*calibration);
  }
  return out;
}

absl::Status PickServiceImpl::LoadImageInputs(const v1::PlanPicksRequest& request, const Resolved& resolved,
                                              PickStageClock* clock, PickRequest* pick, PickInputs* inputs,
                                              const StopCheck& stop) {
  absl::StatusOr<cv::Mat> gray = DecodeRequestImage(request.image());
  if (!gray.ok()) return gray.status();
  inputs->gray = std::move(*gray);
  pick->scene.gray = &inputs->gray;
  if (absl::Status s = clock->Done("decode"); !s.ok()) return s;
  const PlanarDetectionParams params = PlanarDetectionParamsForPick(
      pick->cell->roi_px, resolved.part.template_2d().two_sided(), pick->options.max_detections);
  absl::StatusOr<std::shared_ptr<const PlanarPartDetector>> detector = models_.Detector2d(resolved.part, params);
  if (!detector.ok()) return detector.status();
  inputs->detector = std::move(*detector);
  pick->part.detector = inputs->detector.get();
  // The gripper's collision model gives its footprint on the belt (grasps beside a touching part); a gripper
  // whose model cannot be built leaves it unknown, and grasps on touching parts are then refused by the engine.
  if (resolved.gripper) {
    absl::StatusOr<std::shared_ptr<const GripperCollisionModel>> gripper = models_.Gripper(*resolved.gripper, stop);
    if (absl::IsDeadlineExceeded(gripper.status()) || absl::IsCancelled(gripper.status())) return gripper.status();
    if (gripper.ok()) {
      inputs->gripper = std::move(*gripper);
      pick->gripper.model = inputs->gripper.get();
    }
  }
  // Grasps this cell just reported as failed, at the same place, are not offered again (the scene is the same).
  pick->now_us = NowMicros();
  absl::StatusOr<std::vector<store::PickOutcome>> failures =
      TimedDatabaseCall(rpc_->metrics(), "recent_failures", [&] {
        return repo_->store()->RecentFailures(resolved.cell->name(), pick->now_us - kFailureMemoryUs);
      });
  if (!failures.ok()) return failures.status();
  pick->recent_failures = RecentFailuresFromStore(*failures);
  return clock->Done("model");
}

absl::Status PickServiceImpl::LoadCloudInputs(const v1::PlanPicksRequest& request, const Resolved& resolved,
                                              PickStageClock* clock, PickRequest* pick, PickInputs* inputs,
                                              const StopCheck& stop) {
  absl::StatusOr<DecodedCloud> cloud = DecodeRequestCloud(request);
  if (!cloud.ok()) return cloud.status();
  inputs->cloud = std::move(*cloud);
  pick->scene.cloud = &inputs->cloud->cloud;
  pick->scene.cloud_in_world = inputs->cloud->in_world;
  pick->scene.camera = inputs->cloud->camera;
  if (absl::Status s = clock->Done("decode"); !s.ok()) return s;
  absl::StatusOr<std::shared_ptr<const TriangleMesh>> mesh_O = models_.PartMesh(resolved.part, stop);
  if (!mesh_O.ok()) return mesh_O.status();
  inputs->mesh_O = std::move(*mesh_O);
  absl::StatusOr<std::shared_ptr<const PartModel>> model = models_.Model3d(resolved.part, inputs->mesh_O, stop);
  if (!model.ok()) return model.status();
  inputs->model = std::move(*model);
  pick->part.mesh_O = inputs->mesh_O.get();
  pick->part.model = inputs->model.get();
  if (resolved.gripper) {
    absl::StatusOr<std::shared_ptr<const GripperCollisionModel>> gripper = models_.Gripper(*resolved.gripper, stop);
    if (!gripper.ok()) return gripper.status();
    inputs->gripper = std::move(*gripper);
    pick->gripper.model = inputs->gripper.get();
  }
  return clock->Done("model");
}

absl::Status PickServiceImpl::Plan(grpc::ServerContext* context, const Principal& who,
                                   const v1::PlanPicksRequest& request, v1::PlanPicksResponse* response) {
  PickStageClock clock(rpc_->Deadline(*context));
  if (request.input_case() == v1::PlanPicksRequest::INPUT_NOT_SET) {
    return absl::InvalidArgumentError("PlanPicks needs an input: image, cloud or depth_image");
  }
  const bool image_input = request.input_case() == v1::PlanPicksRequest::kImage;
  if (image_input && request.cell().empty()) {
    return absl::InvalidArgumentError(
        "cell is required for an image: its HOMOGRAPHY calibration maps pixels to robot coordinates");
  }
  if (request.has_x_we() && (image_input || request.cell().empty())) {
    return absl::InvalidArgumentError(
        "x_we (the flange pose at capture) is for a cloud or depth image of a cell whose active calibration is "
        "eye-in-hand; this request has no cell or sends an image");
  }
  PickRequest pick;
  pick.options.max_detections = request.max_detections();
  pick.options.detection_budget_s = detection_budget_s_;
  // A recorded cell's page shows the debug picture of every pick, so the engine draws it for the recorder too.
  pick.options.debug_png = request.debug_png() || (recorder_ != nullptr && recorder_->Records(request.cell()));
  if (absl::Status s = ValidatePickOptions(pick.options); !s.ok()) return s;
  absl::StatusOr<Resolved> resolved = Resolve(who, request);
  if (!resolved.ok()) return resolved.status();
  if (resolved->gripper) {
    absl::StatusOr<PickGripper> gripper = PickGripperFromProto(*resolved->gripper);
    if (!gripper.ok()) return gripper.status();
    pick.gripper = *gripper;
  }
  SetReplyHeader(resolved->part, resolved->gripper ? &*resolved->gripper : nullptr,
                 resolved->calibration ? &*resolved->calibration : nullptr, response);
  if (absl::Status s = clock.Done("resolve"); !s.ok()) return s;

  if (resolved->cell) {
    absl::StatusOr<PickCell> cell = PickCellFromProto(*resolved->cell, *resolved->calibration, image_input,
                                                      request.has_x_we() ? &request.x_we() : nullptr);
    if (!cell.ok()) return cell.status();
    pick.cell = std::move(*cell);
    if (!image_input) *response->mutable_x_ws() = PoseToProto(pick.cell->sensor_to_world.X_WS());
  }
  pick.part.name = resolved->part.name();
  absl::StatusOr<std::vector<GraspPointModel>> grasp_points = GraspPointsFromPart(resolved->part);
  if (!grasp_points.ok()) return grasp_points.status();
  pick.part.grasp_points = std::move(*grasp_points);
  PickInputs inputs;
  const StopCheck stop = rpc_->StopFor(*context);
  absl::Status loaded = image_input ? LoadImageInputs(request, *resolved, &clock, &pick, &inputs, stop)
                                    : LoadCloudInputs(request, *resolved, &clock, &pick, &inputs, stop);
  if (!loaded.ok()) return loaded;
  absl::StatusOr<PickResult> result = binpick::PlanPicks(pick, &clock);
  if (!result.ok()) return result.status();
  PickResultToProto(*result, response);
  StageTimingsToProto(clock.timings(), response);
  return absl::OkStatus();
}

grpc::Status PickServiceImpl::ReportPickOutcome(grpc::ServerContext* context,
                                                const v1::ReportPickOutcomeRequest* request,
                                                v1::ReportPickOutcomeResponse*) {
  return rpc_->Run(context, "ReportPickOutcome", [&](const Principal& who) -> absl::Status {
    if (absl::StatusOr<std::string> id = IdOf(request->cell(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, request->cell()); !s.ok()) return s;
    if (absl::StatusOr<std::string> id = IdOf(request->part(), "parts"); !id.ok()) return id.status();
    if (request->grasp_point().empty()) return absl::InvalidArgumentError("grasp_point is required");
    if (absl::Status s = CheckReportId(request->report_id()); !s.ok()) return s;
    absl::StatusOr<store::PickOutcome> outcome_or = OutcomeOf(*request);
    if (!outcome_or.ok()) return outcome_or.status();
    store::PickOutcome& outcome = *outcome_or;
    outcome.cell = request->cell();
    outcome.part = request->part();
    outcome.grasp_point = request->grasp_point();
    outcome.reason = request->reason();
    outcome.report_id = request->report_id();
    // A grasp not attempted may have been refused for its very pose (NaN, outside the workspace): its X_WT is kept
    // when it is a valid pose and otherwise left out (0, 0, 0); an executed grasp must say where the TCP went.
    absl::StatusOr<Eigen::Isometry3d> X_WT = PoseFromProto(request->x_wt(), "X_WT");
    if (!outcome.attempted && (request->x_wt().position_m_size() == 0 || !X_WT.ok())) {
      return repo_->store()->RecordPickOutcome(outcome);
    }
    if (request->x_wt().position_m_size() == 0) return absl::InvalidArgumentError("X_WT of the executed grasp is required");
    if (!X_WT.ok()) return X_WT.status();
    outcome.x_m = X_WT->translation().x();
    outcome.y_m = X_WT->translation().y();
    outcome.z_m = X_WT->translation().z();
    absl::Status recorded = TimedDatabaseCall(rpc_->metrics(), "record_outcome",
                                              [&] { return repo_->store()->RecordPickOutcome(outcome); });
    if (!recorded.ok()) return recorded;
    if (rpc_->metrics() != nullptr) rpc_->metrics()->ObservePickOutcome(outcome.cell, outcome.success);
    if (recorder_ != nullptr) {
      recorder_->JoinOutcome(outcome.cell, X_WT->translation(),
                             RecordedOutcome{outcome.grasp_point, 0, outcome.success, outcome.reason, NowMicros()});
    }
    return absl::OkStatus();
  });
}

grpc::Status PickServiceImpl::GetPickStats(grpc::ServerContext* context, const v1::GetPickStatsRequest* request,
                                           v1::PickStats* response) {
  return rpc_->Run(context, "GetPickStats", [&](const Principal& who) -> absl::Status {
    if (absl::StatusOr<std::string> id = IdOf(request->cell(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, request->cell()); !s.ok()) return s;
    if (absl::StatusOr<v1::Cell> cell = repo_->Get<v1::Cell>(request->cell(), 0, false); !cell.ok()) {
      return cell.status();
    }
    absl::StatusOr<std::vector<store::PickOutcomeCount>> counts = TimedDatabaseCall(
        rpc_->metrics(), "count_outcomes", [&] { return repo_->store()->CountPickOutcomes(request->cell()); });
    if (!counts.ok()) return counts.status();
    response->set_cell(request->cell());
    int64_t attempts = 0, successes = 0, not_attempted = 0;
    for (const store::PickOutcomeCount& c : *counts) {
      v1::GraspPointStats* g = response->add_grasp_points();
      g->set_part(c.part);
      g->set_grasp_point(c.grasp_point);
      g->set_attempts(c.attempts);
      g->set_successes(c.successes);
      g->set_success_rate(c.attempts > 0 ? static_cast<double>(c.successes) / c.attempts : 0.0);
      g->set_not_attempted(c.not_attempted);
      attempts += c.attempts;
      successes += c.successes;
      not_attempted += c.not_attempted;
    }
    response->set_not_attempted(not_attempted);
    response->set_attempts(attempts);
    response->set_successes(successes);
    response->set_success_rate(attempts > 0 ? static_cast<double>(successes) / attempts : 0.0);
    return absl::OkStatus();
  });
}

}  // namespace binpick::server
