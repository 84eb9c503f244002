#include "clients/cpp/teach_command.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "absl/strings/str_cat.h"
#include "clients/cpp/json_format.h"
#include "clients/cpp/pick_commands.h"
#include "clients/cpp/resource_files.h"
#include "engine/cloud/cloud_io.h"
#include "engine/cloud/packed_cloud.h"
#include "engine/mesh/ply_mesh_writer.h"
#include "engine/teach/part_teaching.h"

namespace binpick::client {
namespace {

namespace v1 = binpick::v1;

struct TeachOptions {
  std::string id, units = "mm", sensor_poses, display_name, grasps;
  std::vector<std::string> scans;
};

absl::StatusOr<double> MetresPerUnit(const std::string& units) {
  absl::StatusOr<v1::LengthUnit> unit = ParseLengthUnit(units);
  if (!unit.ok()) return unit.status();
  switch (*unit) {
    case v1::LENGTH_UNIT_METRE: return 1.0;
    case v1::LENGTH_UNIT_CENTIMETRE: return 0.01;
    case v1::LENGTH_UNIT_INCH: return 0.0254;
    default: return 0.001;
  }
}

// `n` numbers of a JSON array, or empty when it is not one.
std::vector<double> NumbersOf(const nlohmann::json& j, size_t n) {
  std::vector<double> out;
  if (!j.is_array() || j.size() != n) return out;
  for (const nlohmann::json& v : j) {
    if (!v.is_number()) return {};
    out.push_back(v.get<double>());
  }
  return out;
}

// X_WS from a 4x4 row-major matrix ([[..],[..],[..],[..]]) or {"position":[x,y,z],"quaternion_wxyz":[w,x,y,z]},
// positions in `metres_per_unit`.
absl::StatusOr<Eigen::Isometry3d> PoseFromJson(const nlohmann::json& j, double metres_per_unit, const std::string& what) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  Eigen::Matrix4d m = Eigen::Matrix4d::Constant(NAN);
  for (int r = 0; r < 4 && j.is_array() && j.size() == 4; ++r) {
    const std::vector<double> row = NumbersOf(j[r], 4);
    for (int c = 0; c < 4 && !row.empty(); ++c) m(r, c) = row[c];
  }
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if (m.allFinite() && (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-3 && R.determinant() > 0 &&
      m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1))) {
    X.linear() = R;
    X.translation() = metres_per_unit * m.topRightCorner<3, 1>();
    return X;
  }
  const std::vector<double> p = j.is_object() && j.contains("position") ? NumbersOf(j["position"], 3) : std::vector<double>{};
  const std::vector<double> q =
      j.is_object() && j.contains("quaternion_wxyz") ? NumbersOf(j["quaternion_wxyz"], 4) : std::vector<double>{};
  if (p.size() == 3 && q.size() == 4 && std::isfinite(p[0] + p[1] + p[2]) &&
      std::abs(Eigen::Vector4d(q[0], q[1], q[2], q[3]).norm() - 1.0) < 1e-3) {
    X.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
    X.translation() = metres_per_unit * Eigen::Vector3d(p[0], p[1], p[2]);
    return X;
  }
  return absl::InvalidArgumentError(what + ": X_WS must be a 4x4 rigid matrix (rows, last row 0 0 0 1) or "
                                           "{\"position\":[x,y,z],\"quaternion_wxyz\":[w,x,y,z]} with a unit quaternion");
}

// The sensor poses of poses.json by scan file name (as given, or its last path component).
absl::StatusOr<std::map<std::string, Eigen::Isometry3d>> LoadSensorPoses(const std::string& path) {
  absl::StatusOr<std::string> bytes = ReadFileBytes(path);
  if (!bytes.ok()) return bytes.status();
  const nlohmann::json j = nlohmann::json::parse(*bytes, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("scans") || !j["scans"].is_array()) {
    return absl::InvalidArgumentError(path + " must be {\"units\":\"mm\",\"scans\":[{\"file\":...,\"X_WS\":...}]}");
  }
  const bool units_ok = !j.contains("units") || j["units"].is_string();
  absl::StatusOr<double> mpu = MetresPerUnit(units_ok && j.contains("units") ? j["units"].get<std::string>() : "mm");
  if (!units_ok) return absl::InvalidArgumentError(path + ": \"units\" must be a string (mm, m, cm, in)");
  if (!mpu.ok()) return mpu.status();
  std::map<std::string, Eigen::Isometry3d> poses;
  for (const nlohmann::json& s : j["scans"]) {
    if (!s.is_object() || !s.contains("file") || !s["file"].is_string() || !s.contains("X_WS")) {
      return absl::InvalidArgumentError(path + ": every scan needs \"file\" and \"X_WS\"");
    }
    const std::string file = s["file"].get<std::string>();
    absl::StatusOr<Eigen::Isometry3d> X_WS = PoseFromJson(s["X_WS"], *mpu, absl::StrCat(path, " scan ", file));
    if (!X_WS.ok()) return X_WS.status();
    poses[file] = *X_WS;
  }
  return poses;
}

absl::StatusOr<std::vector<TeachScan>> LoadScans(const TeachOptions& o) {
  absl::StatusOr<double> mpu = MetresPerUnit(o.units);
  if (!mpu.ok()) return mpu.status();
  std::map<std::string, Eigen::Isometry3d> poses;
  if (!o.sensor_poses.empty()) {
    absl::StatusOr<std::map<std::string, Eigen::Isometry3d>> p = LoadSensorPoses(o.sensor_poses);
    if (!p.ok()) return p.status();
    poses = std::move(*p);
  }
  std::vector<TeachScan> scans;
  for (const std::string& file : o.scans) {
    absl::StatusOr<LoadedCloud> loaded = LoadCloudFile(file, *mpu);
    if (!loaded.ok()) return absl::Status(loaded.status().code(), absl::StrCat(file, ": ", loaded.status().message()));
    TeachScan s;
    s.cloud_S = std::move(loaded->cloud);
    s.name = file;
    if (!o.sensor_poses.empty()) {
      auto it = poses.find(file);
      if (it == poses.end()) it = poses.find(std::filesystem::path(file).filename().string());
      if (it == poses.end()) return absl::InvalidArgumentError(absl::StrCat(o.sensor_poses, " has no X_WS for ", file));
      s.X_WS = it->second;
    }
    scans.push_back(std::move(s));
  }
  return scans;
}

v1::PartTeachRecord TeachRecord(const TaughtPart& t) {
  v1::PartTeachRecord r;
  r.set_merged_points_xyz_f32(PackXyz(t.merged_O.points));
  r.set_merged_normals_xyz_f32(PackXyz(t.merged_O.normals));
  r.set_scan_count(static_cast<int32_t>(t.scans.size()));
  r.set_frame_o(t.frame_O);
  r.set_surface_distance_median_mm(t.fidelity.median_m * 1e3);
  r.set_surface_distance_p95_mm(t.fidelity.p95_m * 1e3);
  r.set_surface_seen_percent(t.coverage.seen_share * 100.0);
  for (const std::string& s : t.coverage.unseen_sides) r.add_unseen_sides(s);
  r.set_estimated_symmetry(t.symmetry.description);
  for (const std::string& w : t.warnings) r.add_warnings(w);
  return r;
}

// The taught 2D template as the part's template_2d (PNG mask, mm per pixel, O in the mask); false when it does not
// encode.
bool SetTemplate2d(const PartTemplate2d& t, v1::Template2D* out) {
  std::vector<uchar> png;
  if (!cv::imencode(".png", t.mask(), png)) return false;
  out->set_mask_png(std::string(png.begin(), png.end()));
  out->set_mask_mm_per_px(t.m_per_px() * 1e3);
  out->add_origin_px(t.p_mask_O().x);
  out->add_origin_px(t.p_mask_O().y);
  return true;
}

void PrintTaught(const TaughtPart& t, const v1::Part& stored) {
  std::printf("%s  revision %lld  source SCAN: mesh %zu triangles (%.1f mm across)\n", stored.name().c_str(),
              static_cast<long long>(stored.revision()), t.mesh_O.triangles.size(), t.mesh_O.BoundsDiagonal() * 1e3);
  std::printf("frame O: %s\n", t.frame_O.c_str());
  for (const TaughtScan& s : t.scans) {
    std::printf("  %s: %lld points, %lld on %d support plane(s), part %lld points, overlap %.0f %% (%.0f %% where the "
                "others could see it)%s\n", s.name.c_str(), static_cast<long long>(s.input_points),
                static_cast<long long>(s.support_points), s.support_planes, static_cast<long long>(s.part_points),
                s.overlap * 100.0, s.covisible_overlap * 100.0, s.by_sensor_pose ? " (sensor pose)" : "");
  }
  std::printf("merged: %zu points (%lld outliers removed); surface distance median %.2f mm, p95 %.2f mm\n",
              t.merged_O.size(), static_cast<long long>(t.outliers_removed), t.fidelity.median_m * 1e3,
              t.fidelity.p95_m * 1e3);
  std::printf("surface seen: %.0f %%; estimated symmetry: %s\n", t.coverage.seen_share * 100.0,
              t.symmetry.description.c_str());
  if (t.template_2d) {
    const cv::RotatedRect& r = t.template_2d->min_area_rect_O();
    std::printf("2D template: the silhouette above the support along O's Z, %.0f x %.0f mm, %.0f mm^2\n",
                r.size.width * 1e3, r.size.height * 1e3, t.template_2d->area_m2() * 1e6);
  }
  for (const std::string& w : t.warnings) std::printf("warning: %s\n", w.c_str());
}

int RunTeach(const TeachOptions& o, const ClientOptions& options, bool json) {
  absl::StatusOr<std::vector<TeachScan>> scans = LoadScans(o);
  absl::StatusOr<TaughtPart> taught = scans.ok() ? TeachPartFromScans(*scans) : absl::StatusOr<TaughtPart>(scans.status());
  if (!taught.ok()) {
    std::fprintf(stderr, "binpick: teach: %s (nothing stored)\n", std::string(taught.status().message()).c_str());
    return 2;
  }
  v1::CreatePartRequest req;
  req.set_part_id(o.id);
  v1::Part* part = req.mutable_part();
  part->set_display_name(o.display_name);
  part->mutable_mesh()->set_data(WritePlyMesh(taught->mesh_O));
  part->mutable_mesh()->set_format(v1::MESH_FORMAT_PLY);
  part->mutable_mesh()->set_unit(v1::LENGTH_UNIT_METRE);
  part->set_source(v1::PART_SOURCE_SCAN);
  *part->mutable_teach() = TeachRecord(*taught);
  if (taught->template_2d && !SetTemplate2d(*taught->template_2d, part->mutable_template_2d())) {
    std::fprintf(stderr, "binpick: teach: the 2D template did not encode as PNG (nothing stored)\n");
    return 2;
  }
  if (!o.grasps.empty()) {
    if (absl::Status s = LoadGraspPointsFile(o.grasps, part); !s.ok()) {
      std::fprintf(stderr, "binpick: %s (nothing stored)\n", std::string(s.message()).c_str());
      return 2;
    }
  }
  Client c(options);
  v1::Part reply;
  const grpc::Status status = c.parts().CreatePart(c.NewContext().get(), req, &reply);
  if (!status.ok()) {
    std::fprintf(stderr, "binpick: %s: %s\n", GrpcCodeName(status.error_code()), status.error_message().c_str());
    return static_cast<int>(status.error_code());
  }
  if (json) {
    reply.mutable_teach()->clear_merged_points_xyz_f32();
    reply.mutable_teach()->clear_merged_normals_xyz_f32();
    std::cout << ToJson(reply).dump(2) << "\n";
  } else {
    PrintTaught(*taught, reply);
  }
  return 0;
}

}  // namespace

void AddTeachCommand(CLI::App* parts, const ClientOptions* options, const bool* json, int* exit_code) {
  auto o = std::make_shared<TeachOptions>();
  CLI::App* teach = parts->add_subcommand("teach", "teach a part from 1-4 scans of it (no CAD): docs/teach.md");
  teach->add_option("--id", o->id, "id: 1-63 of [a-z0-9._-]")->required();
  teach->add_option("--scan", o->scans, "PLY/PCD scan of the part alone on a flat support (repeat, 1-4)")->required();
  teach->add_option("--units", o->units, "units of the scans: mm|m|cm|in")->capture_default_str();
  teach->add_option("--sensor-poses", o->sensor_poses,
                    "JSON {\"units\":\"mm\",\"scans\":[{\"file\":..,\"X_WS\":4x4 or pose}]}");
  teach->add_option("--display-name", o->display_name, "human-readable name");
  teach->add_option("--grasps", o->grasps, "grasp points JSON file (frame O: see the reply)");
  teach->callback([=]() { *exit_code = RunTeach(*o, *options, *json); });
}

}  // namespace binpick::client
