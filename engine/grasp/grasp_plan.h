#pragma once
// The inputs, parameters and results of the grasp planner (PlanGrasps, grasp_planner.h) and of its stages:
// rejection reasons and verdicts, the candidate key, planned and rejected grasps, statistics. Plain value types;
// GraspPlannerInput borrows its pointers for the call.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "engine/cloud/point_cloud.h"
#include "engine/geometry/angles.h"
#include "engine/grasp/cloud_ray_collision.h"
#include "engine/grasp/grasp_candidates.h"
#include "engine/grasp/gripper_collision_model.h"
#include "engine/grasp/removal_simulation.h"
#include "engine/grasp/suction_seal.h"
#include "engine/mesh/triangle_mesh.h"

namespace binpick {

enum class GraspRejection {
  kUnspecified = 0,
  kLowConfidence,   // the instance's recognition score is below min_instance_score
  kTilt,            // the approach axis tilts from world vertical more than max_tilt
  kCloudCollision,  // at the grasp pose the gripper enters occupied or unknown space
  kBinCollision,    // at the grasp pose the gripper intersects the bin
  kApproachPath,    // the approach from the pre-grasp pose collides (cloud or bin)
  kRetreatPath,     // the lift with the held part collides (cloud or bin)
  kNoSeal,          // suction cup: the observed surface under the lip is not one flat face of the picked part
  kNotPlanned,      // beyond max_instances, or the deadline passed before this instance
};
const char* GraspRejectionName(GraspRejection reason);  // "CLOUD_COLLISION", ...

enum class PickVerdict {
  kGraspsFound = 0,     // at least one grasp passed every test
  kBinEmpty,            // no part instance was given (nothing recognised in the bin)
  kNoPickablePart,      // parts were seen, but every candidate was rejected
};
const char* PickVerdictName(PickVerdict verdict);

// What to plan on. Pointers are borrowed for the call.
struct GraspPlannerInput {
  std::vector<InstancePose> instances;            // accepted detections: X_WO and recognition score (0..1)
  const TriangleMesh* part_mesh_O = nullptr;      // the part (metres): labels its points, the held part
  std::vector<GraspPointModel> grasp_points;      // X_OG with symmetry and priority; at least one
  Eigen::Isometry3d X_GT = Eigen::Isometry3d::Identity();  // TCP in the grasp frame (the gripper's offset)
  const GripperCollisionModel* gripper_T = nullptr;        // cached per gripper revision
  const PointCloud* cloud_W = nullptr;            // the scene, in W
  Eigen::Vector3d p_WS = Eigen::Vector3d::Zero(); // sensor origin in W
  const TriangleMesh* bin_mesh_W = nullptr;       // optional: walls and floor of the cell's bin, in W
  Eigen::Vector3d down_W = -Eigen::Vector3d::UnitZ();  // world vertical, pointing down (unit)
  double suction_lip_radius_m = 0.0;              // > 0: a suction cup of this lip radius (seal check); 0: none
};

struct GraspPlannerParams {
  double max_tilt_rad = 30.0 * kPi / 180.0;  // approach axis (+Z_T) from down_W
  double min_instance_score = 0.0;
  int max_instances = 0;                      // plan the best N instances only (0 = all)
  InstanceLabelParams labels;                 // tolerance for "explained by the picked instance"
  RayCloudParams ray_cloud;
  RemovalSimulationParams removal;
  double held_part_margin_m = 0.003;          // inflation of the held part's collision mesh (retreat)
  SuctionSealParams seal;                     // used when input.suction_lip_radius_m > 0
  RayCulling culling = RayCulling::kComponentBounds;
  bool measure_clearance = true;
  // Score weights (see the header comment).
  double confidence_weight = 1.0;
  double height_weight = 0.5;
  double tilt_weight = 0.2;
  double clearance_weight = 0.3;
  double clearance_cap_m = 0.015;
  GraspRankingParams ranking;                 // priority_weight, wrist_weight_per_rad, R_W_reference
  std::optional<std::chrono::steady_clock::time_point> deadline;  // DeadlineExceeded when passed between instances
};

// One candidate: instance, grasp point and symmetric variant (index into SymmetricGraspFrames).
struct GraspCandidateKey {
  int instance = 0;
  int grasp_point = 0;
  int variant = 0;
};

struct PlannedGrasp {
  GraspCandidateKey key;
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  double score = 0.0;
  double tilt_rad = 0.0;
  double wrist_yaw_rad = 0.0;
  double height_m = 0.0;     // height of the grasp point G along up_W (its part's height in the pile)
  double clearance_m = 0.0;  // lower bound at the grasp pose (+infinity: clear beyond the outermost shell)
};

struct RejectedGrasp {
  GraspCandidateKey key;
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  GraspRejection reason = GraspRejection::kUnspecified;
  std::string detail;  // e.g. "12 rays hit", "retreat blocked at 35 mm"
};

struct GraspPlanStats {
  int instances_given = 0, instances_planned = 0;
  int candidates = 0, accepted = 0, rejected = 0;
  std::vector<int> rejected_by_reason;  // indexed by GraspRejection
  int64_t cloud_points = 0, filled_points = 0;
  int64_t rays_cast = 0, points_culled = 0, points_tested = 0;
  double prepare_s = 0.0;   // ray cloud, index, labels, bin and held-part scenes; of which:
  double prepare_rays_s = 0.0;    //   RayCloud::Build (rays, hole filling, angular index)
  double prepare_labels_s = 0.0;  //   RayCloud::LabelInstances (points explained by each instance)
  double prepare_scenes_s = 0.0;  //   the bin scene and the held part's collision model
  double grasp_test_s = 0.0;
  double removal_s = 0.0;
  double total_s = 0.0;
};

struct GraspPlan {
  PickVerdict verdict = PickVerdict::kBinEmpty;
  std::vector<PlannedGrasp> grasps;      // best first, one per (instance, grasp point)
  std::vector<RejectedGrasp> rejections;
  GraspPlanStats stats;
};

}  // namespace binpick
