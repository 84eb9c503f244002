#pragma once
// PickRequest: everything one PlanPicks needs, in engine types: the decoded scene (a cloud for the 3D path, a gray
// image for the 2D path), the part's models and grasp points, the gripper, the cell's geometry and calibration,
// the cell's recent failures, and the options. The caller (the server) decodes, loads and caches; the engine
// decides (engine/pick/plan_picks.h). Pointers are borrowed for the call; plain data.
//
// Frames: S sensor, W the cell's world, B bin, O part, G grasp point, T TCP, I image (px). SI units.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "engine/cloud/pinhole_camera.h"
#include "engine/cloud/point_cloud.h"
#include "engine/grasp/grasp_candidates.h"
#include "engine/geometry/angles.h"
#include "engine/grasp/gripper_collision_model.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/pick/cell_bin.h"
#include "engine/pick/failure_memory.h"
#include "engine/pick/sensor_to_world_mapping.h"
#include "engine/recognition2d/planar_part_detector.h"
#include "engine/recognition3d/part_model.h"

namespace binpick {

// The sensor data of one pick: exactly one of `cloud` (3D) and `gray` (2D) is set.
struct PickScene {
  // 3D: the scene cloud (metres; organized or not), in S, or in W when cloud_in_world (then the cell's
  // calibration maps it back to S, so a cell is required).
  const PointCloud* cloud = nullptr;
  bool cloud_in_world = false;
  std::optional<PinholeCamera> camera;  // 3D from a depth image: its intrinsics (the debug picture's view)
  // 2D: the camera image, CV_8UC1.
  const cv::Mat* gray = nullptr;
};

// The part: its name (for messages and the failure memory), its grasp points and the model of the path taken.
struct PickPart {
  std::string name;                           // "parts/{part}"
  std::vector<GraspPointModel> grasp_points;  // X_OG with symmetry and priority; may be empty (then no grasps)
  // 3D: the voting model and the mesh it was built from (metres, O); required with PickScene::cloud.
  const PartModel* model = nullptr;
  const TriangleMesh* mesh_O = nullptr;
  // 2D: the detector built with PlanarDetectionParamsForPick (engine/pick/belt_pick_planner.h); required with
  // PickScene::gray.
  const PlanarPartDetector* detector = nullptr;
};

// The gripper; a pick without one plans no 3D grasps (2D grasps use X_GT alone).
struct PickGripper {
  const GripperCollisionModel* model = nullptr;             // 3D: its collision model; null = no gripper
  Eigen::Isometry3d X_GT = Eigen::Isometry3d::Identity();   // TCP in the grasp frame (the gripper's offset)
  double suction_cup_diameter_m = 0.0;                      // > 0: a suction cup (its lip must seal); 0: none
};

// The approach tilt limit of a cell that sets none (the grasp planner's default).
inline constexpr double kDefaultMaxTiltRad = 30.0 * kDegToRad;

// The cell's geometry and calibration.
struct PickCell {
  std::optional<CellBin> bin;             // 3D: the bin (ROI, floor and walls, bin collision); unset = none known
  std::optional<double> max_tilt_rad;     // approach tilt limit from the vertical; unset = kDefaultMaxTiltRad
  cv::Rect roi_px;                        // 2D: region of interest; empty = the whole image
  SensorToWorldMapping sensor_to_world;   // 3D: S -> W
  cv::Matx33d H_WI = cv::Matx33d::eye();  // 2D: image px -> the belt plane's (x, y) in W, metres
  double plane_z_m = 0.0;                 // 2D: height of the belt plane in W
};

struct PickOptions {
  int max_detections = 0;  // most instances to report, 0..100; 0 = the default (2D: 8; 3D: 4, widened to 12)
  bool debug_png = false;  // render the annotated picture into PickResult::debug_png
  // 3D: the detector's time budget, seconds; 0 = BinDetectionBudgetS of the time left (engine/pick/
  // bin_pick_planner.h). Not in the API: for tests and benchmarks that need a given budget.
  double detection_budget_s = 0.0;
  // 3D: run the detector's turn-over check (DetectionParams::check_turn_overs, off by default). Not in the API: for
  // evaluations.
  bool check_turn_overs = false;
};

struct PickRequest {
  PickScene scene;
  PickPart part;
  PickGripper gripper;
  std::optional<PickCell> cell;            // unset: no cell (3D only; the answer is in S)
  std::vector<RecentFailure> recent_failures;  // the cell's failures of the last kFailureMemoryUs, newest first
  int64_t now_us = 0;                      // Unix epoch microseconds (the failures' ages)
  PickOptions options;
};

}  // namespace binpick
