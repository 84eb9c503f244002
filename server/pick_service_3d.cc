// PickServiceImpl::Plan3d: PlanPicks for point clouds and depth images (seed 000): recognition3d finds the
// instances, the grasp planner tests the gripper against the cloud and the bin and ranks the grasps.

#include <cmath>

#include "absl/strings/str_cat.h"
#include "engine/cloud/depth_image_cloud.h"
#include "engine/cloud/packed_cloud.h"
#include "engine/grasp/grasp_planner.h"
#include "engine/mesh/bin_mesh.h"
#include "engine/recognition3d/part_detector.h"
#include "engine/render/debug_overlay_3d.h"
#include "server/pick_service.h"
#include "server/pick_stages.h"
#include "server/proto_convert.h"
#include "server/resource_validation.h"
#include "server/sensor_to_world_mapping.h"

namespace binpick::server {
namespace {

namespace v1 = binpick::v1;
constexpr double kRadToDeg = 180.0 / M_PI;

double MetresPerUnit(v1::LengthUnit unit) {
  switch (unit) {
    case v1::LENGTH_UNIT_METRE: return 1.0;
    case v1::LENGTH_UNIT_MILLIMETRE: return 1e-3;
    case v1::LENGTH_UNIT_CENTIMETRE: return 1e-2;
    case v1::LENGTH_UNIT_INCH: return 0.0254;
    default: return 0.0;
  }
}

std::chrono::steady_clock::duration Seconds(double s) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(s));
}

v1::RejectionReason ReasonOf(GraspRejection r) {
  switch (r) {
    case GraspRejection::kLowConfidence: return v1::REJECTION_REASON_LOW_CONFIDENCE;
    case GraspRejection::kTilt: return v1::REJECTION_REASON_TILT;
    case GraspRejection::kCloudCollision: return v1::REJECTION_REASON_CLOUD_COLLISION;
    case GraspRejection::kBinCollision: return v1::REJECTION_REASON_BIN_COLLISION;
    case GraspRejection::kApproachPath: return v1::REJECTION_REASON_APPROACH_PATH;
    case GraspRejection::kRetreatPath: return v1::REJECTION_REASON_RETREAT_PATH;
    case GraspRejection::kNoSeal: return v1::REJECTION_REASON_NO_SEAL;
    case GraspRejection::kNotPlanned: return v1::REJECTION_REASON_OVER_LIMIT;
    default: return v1::REJECTION_REASON_UNSPECIFIED;
  }
}

PartSymmetry SymmetryOf(const v1::Symmetry& s) {
  PartSymmetry symmetry;
  if (s.axis_size() == 3) symmetry.axis_O = Eigen::Vector3d(s.axis(0), s.axis(1), s.axis(2)).normalized();
  if (s.kind() == v1::SYMMETRY_KIND_DISCRETE) {
    symmetry.kind = PartSymmetry::Kind::kDiscrete;
    symmetry.order = s.order();
  } else if (s.kind() == v1::SYMMETRY_KIND_CONTINUOUS) {
    symmetry.kind = PartSymmetry::Kind::kContinuous;
  }
  return symmetry;
}

// The scene cloud in S from the request's cloud or depth image.
absl::StatusOr<PointCloud> SceneCloud_S(const v1::PlanPicksRequest& request, const Eigen::Isometry3d& X_WS,
                                        bool have_cell) {
  if (request.has_cloud()) {
    const v1::PointCloud& c = request.cloud();
    absl::StatusOr<PointCloud> cloud = UnpackXyzCloud(c.points_xyz_f32(), c.normals_xyz_f32(), MetresPerUnit(c.unit()),
                                                      c.width_px(), c.height_px());
    if (!cloud.ok()) return absl::Status(cloud.status().code(), absl::StrCat("cloud: ", cloud.status().message()));
    if (!c.in_world()) return cloud;
    if (!have_cell) {
      return absl::InvalidArgumentError("cloud.in_world needs a cell: its calibration maps world back to the sensor");
    }
    return TransformCloud(*cloud, X_WS.inverse());
  }
  const v1::DepthImage& d = request.depth_image();
  absl::StatusOr<cv::Mat> depth = DecodeDepthImage16(d.data(), d.raw_uint16(), d.width_px(), d.height_px());
  if (!depth.ok()) return depth.status();
  PinholeCamera camera;
  camera.width_px = depth->cols;
  camera.height_px = depth->rows;
  camera.fx_px = d.fx_px();
  camera.fy_px = d.fy_px();
  camera.cx_px = d.cx_px();
  camera.cy_px = d.cy_px();
  if (absl::Status s = ValidatePinholeCamera(camera); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("depth_image intrinsics: ", s.message()));
  }
  if (!(d.depth_scale_m() > 0) || !std::isfinite(d.depth_scale_m())) {
    return absl::InvalidArgumentError("depth_image.depth_scale_m must be > 0 (e.g. 0.001 for millimetre steps)");
  }
  return DepthImageToCloud(*depth, d.depth_scale_m(), camera);
}

// The cell's bin: its frame B in S and its inner size (metres); unset without a cell or a bin.
struct CellBin {
  Eigen::Isometry3d X_SB;
  Eigen::Vector3d inner_size_m;
};
std::optional<CellBin> CellBin_S(const v1::Cell* cell, const Eigen::Isometry3d& X_WS) {
  if (cell == nullptr || cell->bin().inner_size_m_size() != 3) return std::nullopt;
  absl::StatusOr<Eigen::Isometry3d> X_WB = PoseFromProto(cell->bin().x_wb(), "bin.X_WB");
  if (!X_WB.ok()) return std::nullopt;
  const auto& size = cell->bin().inner_size_m();
  return CellBin{X_WS.inverse() * *X_WB, Eigen::Vector3d(size[0], size[1], size[2])};
}

// The bin as a box in S (axis-aligned hull of its corners), up to half a part diameter above the walls.
Eigen::AlignedBox3d BinRoi_S(const CellBin& bin, double diameter_m) {
  const Eigen::Vector3d& size = bin.inner_size_m;
  Eigen::AlignedBox3d roi_S;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p_B((i & 1 ? 0.5 : -0.5) * size[0], (i & 2 ? 0.5 : -0.5) * size[1],
                              i & 4 ? size[2] + 0.5 * diameter_m : -0.005);
    roi_S.extend(bin.X_SB * p_B);
  }
  return roi_S;
}

// The calibration hook: identity without a calibration.
absl::StatusOr<SensorToWorldMapping> CellSensorToWorld(const v1::Calibration* calibration) {
  if (calibration == nullptr) return SensorToWorldMapping();
  return SensorToWorldMapping::FromCalibration(*calibration);
}

}  // namespace

absl::Status PickServiceImpl::Plan3d(const v1::PlanPicksRequest& request, const v1::Cell* cell, const v1::Part& part,
                                     const v1::Gripper* gripper, const Eigen::Isometry3d& X_GT,
                                     const v1::Calibration* calibration, int max_detections, PickStages& stages,
                                     v1::PlanPicksResponse* response) {
  // S -> W from the cell's active calibration (rigid or per-area, see sensor_to_world_mapping.h); without a cell
  // the answer is in S. X_WS is the rigid (or global) transform.
  absl::StatusOr<SensorToWorldMapping> s2w = CellSensorToWorld(calibration);
  if (!s2w.ok()) return s2w.status();
  const Eigen::Isometry3d X_WS = s2w->X_WS();
  absl::StatusOr<PointCloud> cloud_S = SceneCloud_S(request, X_WS, cell != nullptr);
  if (!cloud_S.ok()) return cloud_S.status();
  if (absl::Status s = stages.Done("decode"); !s.ok()) return s;

  const std::string part_key = absl::StrCat(part.name(), "@", part.revision());
  absl::StatusOr<std::shared_ptr<const TriangleMesh>> mesh_O =
      part_meshes_.Get(part_key, [&]() -> absl::StatusOr<std::shared_ptr<const TriangleMesh>> {
        absl::StatusOr<v1::Part> full = repo_->Get<v1::Part>(part.name(), part.revision(), true);
        if (!full.ok()) return full.status();
        absl::StatusOr<TriangleMesh> mesh = ImportApiMesh(full->mesh(), "part.mesh");
        if (!mesh.ok()) return mesh.status();
        return std::make_shared<const TriangleMesh>(std::move(*mesh));
      });
  if (!mesh_O.ok()) return mesh_O.status();
  absl::StatusOr<std::shared_ptr<const PartModel>> model =
      part_models_.Get(part_key, [&]() -> absl::StatusOr<std::shared_ptr<const PartModel>> {
        PartModelParams params;
        params.symmetry = SymmetryOf(part.symmetry());
        return PartModel::Build(**mesh_O, params);
      });
  if (!model.ok()) return model.status();
  if (absl::Status s = stages.Done("model"); !s.ok()) return s;

  DetectionParams params;
  params.max_instances = max_detections;
  const double left_s =
      std::chrono::duration<double>(stages.deadline() - std::chrono::system_clock::now()).count();
  params.time_budget_s = std::max(0.05, std::min(2.0, 0.8 * left_s));
  if (const std::optional<CellBin> bin = CellBin_S(cell, X_WS)) {
    params.roi_S = BinRoi_S(*bin, (*model)->diameter_m());
    params.bin_planes_S = BinPlanes_S(bin->X_SB, bin->inner_size_m);  // floor and walls: left out of the search
  }
  absl::StatusOr<DetectionResult> found = DetectParts(**model, *cloud_S, params);
  if (!found.ok()) return found.status();
  stages.Add("detect.prepare", Seconds(found->prepare_s));
  stages.Add("detect.voting", Seconds(found->voting_s));
  stages.Add("detect.refine", Seconds(found->refine_s));
  stages.Add("detect.verify", Seconds(found->verify_s));
  if (found->first_detection_s >= 0) stages.Add("detect.first_part", Seconds(found->first_detection_s));
  if (absl::Status s = stages.Done("detect"); !s.ok()) return s;

  std::vector<InstancePose> instances;
  for (size_t i = 0; i < found->detections.size(); ++i) {
    const Detection& d = found->detections[i];
    const Eigen::Isometry3d X_WO = s2w->MapPose(d.X_SO);
    instances.push_back({X_WO, d.inlier_fraction});
    v1::Detection* out = response->add_detections();
    out->set_id(static_cast<int>(i));
    *out->mutable_x_wo() = PoseToProto(X_WO);
    out->set_score(d.score);
    out->set_inlier_fraction(d.inlier_fraction);
    out->set_visible_fraction(d.visible_fraction);
    out->set_p_value(d.p_value);
    out->set_fit_rms_mm(d.icp_rms_m * 1e3);
  }

  absl::StatusOr<std::vector<GraspPointModel>> grasp_points = GraspPointsFromPart(part);
  if (!grasp_points.ok()) return grasp_points.status();
  // The debug picture (request.debug_png) is drawn in S: instances, grasps and rejections are collected here.
  DebugOverlay3d overlay;
  overlay.part_mesh_O = mesh_O->get();
  const Eigen::Isometry3d X_SW = X_WS.inverse();
  for (size_t i = 0; i < found->detections.size(); ++i) {
    overlay.instances.push_back({static_cast<int>(i), found->detections[i].X_SO, found->detections[i].score});
  }
  std::shared_ptr<const GripperCollisionModel> gripper_for_picture;
  response->set_unexplained_points(found->unexplained_points);
  // Emptiness does not rest on recognition alone: surface left in the bin means the bin is not empty.
  const int64_t min_unrecognized = std::max<int64_t>(1, static_cast<int64_t>((*model)->points_O().size() / 10));
  if (instances.empty() && !params.bin_planes_S.empty() && found->unexplained_points >= min_unrecognized) {
    v1::Rejection* out = response->add_rejections();
    out->set_reason(v1::REJECTION_REASON_UNRECOGNIZED_SURFACE);
    out->set_message(absl::StrCat(
        found->unexplained_points, " scene points in the bin above its floor (at least ", min_unrecognized,
        " = a tenth of the part's surface) but no ", part.name(),
        " recognized: the bin is not empty (a part showing too little of itself, or a foreign object)"));
    out->set_detection_id(-1);
    response->set_status(v1::PICK_STATUS_NOT_PICKABLE);
  } else if (instances.empty()) {
    response->set_status(v1::PICK_STATUS_NO_PARTS);
  } else if (gripper == nullptr || grasp_points->empty()) {
    v1::Rejection* out = response->add_rejections();
    out->set_reason(gripper == nullptr ? v1::REJECTION_REASON_NO_GRIPPER : v1::REJECTION_REASON_NO_GRASP_POINTS);
    out->set_message(gripper == nullptr
                         ? "no gripper named (request or cell default): grasps need one to be collision-checked"
                         : absl::StrCat(part.name(), " defines no grasp points"));
    out->set_detection_id(-1);
    response->set_status(v1::PICK_STATUS_NOT_PICKABLE);
  } else {
    const std::string gripper_key = absl::StrCat(gripper->name(), "@", gripper->revision());
    absl::StatusOr<std::shared_ptr<const GripperCollisionModel>> gripper_model = gripper_models_.Get(
        gripper_key, [&]() -> absl::StatusOr<std::shared_ptr<const GripperCollisionModel>> {
          absl::StatusOr<v1::Gripper> full = repo_->Get<v1::Gripper>(gripper->name(), gripper->revision(), true);
          if (!full.ok()) return full.status();
          const bool has_collision = full->has_collision_mesh() && !full->collision_mesh().data().empty();
          absl::StatusOr<TriangleMesh> mesh_M = ImportApiMesh(has_collision ? full->collision_mesh() : full->mesh(),
                                                              has_collision ? "gripper.collision_mesh" : "gripper.mesh");
          if (!mesh_M.ok()) return mesh_M.status();
          absl::StatusOr<Eigen::Isometry3d> X_TM = PoseFromProto(full->x_tm(), "gripper.X_TM");
          if (!X_TM.ok()) return X_TM.status();
          GripperCollisionModelParams gp;
          for (const v1::ContactZone& z : full->contact_zones()) {
            gp.contact_zones_B.emplace_back(Eigen::Vector3d(z.min_m(0), z.min_m(1), z.min_m(2)),
                                            Eigen::Vector3d(z.max_m(0), z.max_m(1), z.max_m(2)));
          }
          absl::StatusOr<GripperCollisionModel> built = GripperCollisionModel::Build(*mesh_M, *X_TM, gp);
          if (!built.ok()) return built.status();
          return std::make_shared<const GripperCollisionModel>(std::move(*built));
        });
    if (!gripper_model.ok()) return gripper_model.status();
    gripper_for_picture = *gripper_model;
    const PointCloud cloud_W = s2w->MapCloud(*cloud_S);
    std::optional<TriangleMesh> bin_mesh_W;
    if (cell != nullptr && cell->bin().inner_size_m_size() == 3) {
      const auto& size = cell->bin().inner_size_m();
      bin_mesh_W = MakeBinMesh(Eigen::Vector3d(size[0], size[1], size[2]), cell->bin().wall_thickness_m());
      absl::StatusOr<Eigen::Isometry3d> X_WB = PoseFromProto(cell->bin().x_wb(), "bin.X_WB");
      if (!X_WB.ok()) return X_WB.status();
      bin_mesh_W->Transform(*X_WB);
    }
    GraspPlannerInput input;
    input.instances = instances;
    input.part_mesh_O = mesh_O->get();
    input.grasp_points = *grasp_points;
    input.X_GT = X_GT;
    // A suction cup: its lip must seal on the face it lands on.
    if (gripper->kind() == v1::GRIPPER_KIND_VACUUM) input.suction_lip_radius_m = 0.5 * gripper->cup_diameter_m();
    input.gripper_T = gripper_model->get();
    input.cloud_W = &cloud_W;
    input.p_WS = X_WS.translation();
    input.bin_mesh_W = bin_mesh_W ? &*bin_mesh_W : nullptr;
    // Without a cell, "down" is the sensor's viewing axis and everything is in S.
    input.down_W = Eigen::Vector3d(0, 0, cell != nullptr ? -1.0 : 1.0);
    GraspPlannerParams gparams;
    if (cell != nullptr && cell->max_tilt_deg() > 0) gparams.max_tilt_rad = cell->max_tilt_deg() / kRadToDeg;
    if (cell == nullptr) {
      gparams.ranking.R_W_reference = Eigen::Matrix3d::Identity();  // TCP +Z along S +Z
    }
    gparams.deadline = std::chrono::steady_clock::now() +
                       std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           stages.deadline() - std::chrono::system_clock::now());
    absl::StatusOr<GraspPlan> plan = PlanGrasps(input, gparams);
    if (!plan.ok()) return plan.status();
    for (size_t r = 0; r < plan->grasps.size(); ++r) {
      const PlannedGrasp& g = plan->grasps[r];
      v1::Grasp* out = response->add_grasps();
      out->set_rank(static_cast<int>(r) + 1);
      out->set_detection_id(g.key.instance);
      out->set_grasp_point((*grasp_points)[g.key.grasp_point].name);
      *out->mutable_x_wt() = PoseToProto(g.X_WT);
      out->set_score(g.score);
      out->set_wrist_yaw_deg(g.wrist_yaw_rad * kRadToDeg);
      out->set_tilt_deg(g.tilt_rad * kRadToDeg);
      out->set_clearance_mm(std::isfinite(g.clearance_m) ? g.clearance_m * 1e3 : 0.0);
      overlay.grasps.push_back({static_cast<int>(r) + 1, g.key.instance, X_SW * g.X_WT,
                                (*grasp_points)[g.key.grasp_point].name});
      // Instances whose parts cannot touch this one (centres farther apart than a diameter + 10 mm).
      const Eigen::Vector3d c_O = (*mesh_O)->Bounds().center();
      const Eigen::Vector3d p_W = instances[g.key.instance].X_WO * c_O;
      for (size_t k = 0; k < instances.size(); ++k) {
        if (static_cast<int>(k) == g.key.instance) continue;
        if ((instances[k].X_WO * c_O - p_W).norm() > (*model)->diameter_m() + 0.010) {
          out->add_independent_of_detections(static_cast<int>(k));
        }
      }
    }
    for (const RejectedGrasp& rj : plan->rejections) {
      v1::Rejection* out = response->add_rejections();
      out->set_reason(ReasonOf(rj.reason));
      out->set_message(absl::StrCat(GraspRejectionName(rj.reason), ": ", rj.detail));
      out->set_detection_id(rj.key.instance);
      out->set_grasp_point((*grasp_points)[rj.key.grasp_point].name);
      *out->mutable_x_wt() = PoseToProto(rj.X_WT);
      overlay.rejected.push_back({rj.key.instance, X_SW * rj.X_WT, GraspRejectionName(rj.reason)});
    }
    overlay.approach_distance_m = gparams.removal.approach_distance_m;
    stages.Add("grasps.prepare", Seconds(plan->stats.prepare_s));
    stages.Add("grasps.collision", Seconds(plan->stats.grasp_test_s));
    stages.Add("grasps.removal", Seconds(plan->stats.removal_s));
    response->set_status(plan->verdict == PickVerdict::kGraspsFound ? v1::PICK_STATUS_GRASPS_FOUND
                                                                     : v1::PICK_STATUS_NOT_PICKABLE);
  }
  if (absl::Status s = stages.Done("grasps"); !s.ok()) return s;

  if (request.debug_png()) {
    if (gripper_for_picture != nullptr) overlay.gripper_mesh_T = &gripper_for_picture->collision_mesh_B();
    std::optional<PinholeCamera> camera;
    if (request.has_depth_image()) {
      camera.emplace();
      camera->width_px = cloud_S->width;
      camera->height_px = cloud_S->height;
      camera->fx_px = request.depth_image().fx_px();
      camera->fy_px = request.depth_image().fy_px();
      camera->cx_px = request.depth_image().cx_px();
      camera->cy_px = request.depth_image().cy_px();
    }
    absl::StatusOr<DebugView3d> view = ChooseDebugView3d(*cloud_S, camera ? &*camera : nullptr);
    if (!view.ok()) return view.status();
    overlay.caption = absl::StrCat(part.name(), "  ", overlay.instances.size(), " found, ", overlay.grasps.size(),
                                   " grasps, ", overlay.rejected.size(), " rejected  ",
                                   v1::PickStatus_Name(response->status()));
    absl::StatusOr<std::string> png = RenderDebugOverlay3dPng(*cloud_S, *view, overlay);
    if (!png.ok()) return png.status();
    response->set_debug_png(std::move(*png));
    if (absl::Status s = stages.Done("debug_png"); !s.ok()) return s;
  }
  stages.Total();
  return absl::OkStatus();
}

}  // namespace binpick::server
