#pragma once
// Shared set-up of the grasp benchmarks (grasp_planning_bench, whole_pick_bench): the demo part (L pipe joint),
// its grasp points as the server reads them from data/demo/l_pipe_joint.grasps.json, the demo parallel gripper
// with the contact zone and X_GT of data/demo/parallel_gripper.spec.json, and seeded synthetic bins.
// Units SI. Not thread-safe (benchmarks build their fixtures once, on first use).

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/cloud/point_cloud.h"
#include "engine/common/file_contents.h"
#include "engine/grasp/grasp_planner.h"
#include "engine/mesh/mesh_import.h"
#include "engine/render/synthetic_bin.h"

namespace binpick::bench {

inline std::string SourceRoot() {
#ifdef BINPICK_SOURCE_DIR
  return BINPICK_SOURCE_DIR;  // tests: absolute (__FILE__ is relative to the build directory under ccache base_dir)
#endif
  std::string root = __FILE__;
  const size_t cut = root.rfind("/tests/bench/");
  return cut == std::string::npos ? "." : root.substr(0, cut);
}

// The file's bytes; a bench without its data exits with the reason.
inline std::string ReadFile(const std::string& path) {
  absl::StatusOr<std::string> bytes = ReadFileContents(path);
  if (!bytes.ok()) {
    std::fprintf(stderr, "%s\n", std::string(bytes.status().message()).c_str());
    std::exit(2);
  }
  return *std::move(bytes);
}

inline TriangleMesh DemoPartMesh_O() {
  return *ImportMesh(ReadFile(SourceRoot() + "/data/demo/l_pipe_joint.obj"), MeshFileFormat::kObj, 1e-3);
}

// The demo part's grasp points exactly as stored (12 points, 2-fold symmetric about Z_G).
inline std::vector<GraspPointModel> DemoGraspPoints() {
  std::vector<GraspPointModel> points;
  const nlohmann::json json = nlohmann::json::parse(ReadFile(SourceRoot() + "/data/demo/l_pipe_joint.grasps.json"));
  for (const auto& g : json.at("grasp_points")) {
    GraspPointModel point;
    point.name = g.at("name").get<std::string>();
    const auto& p = g.at("X_OG").at("position_m");
    const auto& q = g.at("X_OG").at("quaternion_wxyz");
    point.X_OG = Eigen::Translation3d(p[0].get<double>(), p[1].get<double>(), p[2].get<double>()) *
                 Eigen::Quaterniond(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>())
                     .normalized();
    if (g.contains("symmetry") && g["symmetry"].at("kind") == "discrete") {
      point.symmetry.kind = GraspSymmetry::Kind::kDiscrete;
      const auto& axis = g["symmetry"].at("axis");
      point.symmetry.axis_G = Eigen::Vector3d(axis[0].get<double>(), axis[1].get<double>(), axis[2].get<double>());
      point.symmetry.order = g["symmetry"].at("order").get<int>();
    }
    point.priority = g.value("priority", 0);
    points.push_back(point);
  }
  return points;
}

// The demo gripper as the server builds it for gripper revision 1 (X_TM = I, default margin and shells).
inline std::unique_ptr<GripperCollisionModel> DemoGripper_T() {
  const TriangleMesh gripper_M =
      *ImportMesh(ReadFile(SourceRoot() + "/data/demo/parallel_gripper.obj"), MeshFileFormat::kObj, 1e-3);
  GripperCollisionModelParams params;
  params.contact_zones_B = {
      Eigen::AlignedBox3d(Eigen::Vector3d(-0.0199, -0.016, -0.050), Eigen::Vector3d(0.0199, 0.016, 0.002))};
  return std::make_unique<GripperCollisionModel>(
      std::move(*GripperCollisionModel::Build(gripper_M, Eigen::Isometry3d::Identity(), params)));
}

// X_GT of the demo gripper spec: the TCP 10 mm below the grasp point (the fingers straddle the 20 mm arm).
inline Eigen::Isometry3d DemoX_GT() { return Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 0.010)); }

inline int ValidPoints(const PointCloud& cloud) {
  int n = 0;
  for (const auto& p : cloud.points) n += p.allFinite() ? 1 : 0;
  return n;
}

}  // namespace binpick::bench
