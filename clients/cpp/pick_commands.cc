#include "clients/cpp/pick_commands.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <sstream>

#include <Eigen/Geometry>
#include <google/protobuf/util/time_util.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "clients/cpp/json_format.h"
#include "clients/cpp/resource_files.h"
#include "engine/cloud/cloud_io.h"
#include "engine/cloud/packed_cloud.h"

namespace binpick::client {
namespace {

namespace v1 = binpick::v1;

std::string Named(const std::string& collection, const std::string& id_or_name) {
  if (id_or_name.empty() || id_or_name.rfind(collection + "/", 0) == 0) return id_or_name;
  return collection + "/" + id_or_name;
}

// Prints the server's refusal; the exit code is its gRPC status code.
int ReportGrpc(const grpc::Status& status) {
  std::fprintf(stderr, "binpick: %s: %s\n", GrpcCodeName(status.error_code()), status.error_message().c_str());
  return static_cast<int>(status.error_code());
}

int ReportLocal(const absl::Status& status) {
  std::fprintf(stderr, "binpick: %s\n", std::string(status.message()).c_str());
  return 2;
}

void PrintPickSummary(const v1::PlanPicksResponse& reply) {
  const std::string tail = !reply.image_quality().verdict().empty() ? "image " + reply.image_quality().verdict()
                                                                    : "frame " + reply.frame();  // 3D: no image verdict
  std::printf("status %s: %d detections, %d grasps, %d rejected; %s\n", v1::PickStatus_Name(reply.status()).c_str(),
              reply.detections_size(), reply.grasps_size(), reply.rejections_size(), tail.c_str());
  const std::string frame = reply.frame().empty() ? "W" : reply.frame();  // the poses' frame: X_WT or X_ST
  for (const v1::Grasp& g : reply.grasps()) {
    const auto& p = g.x_wt().position_m();
    std::printf("  grasp %d: detection %d %-10s X_%sT position [%.1f, %.1f, %.1f] mm, wrist %.1f deg, score %.3f\n",
                g.rank(), g.detection_id(), g.grasp_point().c_str(), frame.c_str(), p[0] * 1e3, p[1] * 1e3,
                p[2] * 1e3, g.wrist_yaw_deg(), g.score());
  }
  for (const v1::Rejection& r : reply.rejections()) {
    std::printf("  rejected: %s: %s\n", v1::RejectionReason_Name(r.reason()).c_str(), r.message().c_str());
  }
  for (const v1::StageTiming& t : reply.timings()) {
    if (t.stage() == "total") {
      std::printf("  server time %.3f ms\n", google::protobuf::util::TimeUtil::DurationToNanoseconds(t.duration()) * 1e-6);
    }
  }
}

}  // namespace

const char* GrpcCodeName(grpc::StatusCode code) {
  static const char* const kNames[] = {"OK", "CANCELLED", "UNKNOWN", "INVALID_ARGUMENT", "DEADLINE_EXCEEDED",
                                       "NOT_FOUND", "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED",
                                       "FAILED_PRECONDITION", "ABORTED", "OUT_OF_RANGE", "UNIMPLEMENTED", "INTERNAL",
                                       "UNAVAILABLE", "DATA_LOSS", "UNAUTHENTICATED"};
  const int i = static_cast<int>(code);
  return i >= 0 && i <= 16 ? kNames[i] : "?";
}

absl::StatusOr<std::vector<std::vector<double>>> ReadNumberCsv(const std::string& path, int columns,
                                                              const std::string& format) {
  absl::StatusOr<std::string> text = ReadFileBytes(path);
  if (!text.ok()) return text.status();
  std::vector<std::vector<double>> rows;
  int line_number = 0;
  for (const std::string& line : std::vector<std::string>(absl::StrSplit(*text, '\n'))) {
    ++line_number;
    std::string l(line);
    l.erase(0, l.find_first_not_of(" \t\r"));
    while (!l.empty() && (l.back() == '\r' || l.back() == ' ')) l.pop_back();
    if (l.empty() || l[0] == '#') continue;
    std::vector<std::string> fields = absl::StrSplit(l, ',');
    std::vector<double> v(columns);
    bool ok = static_cast<int>(fields.size()) == columns;
    for (int i = 0; ok && i < columns; ++i) {
      char* end = nullptr;
      v[i] = std::strtod(fields[i].c_str(), &end);
      ok = end != fields[i].c_str() && (*end == '\0' || *end == ' ');
    }
    if (!ok) {
      if (rows.empty() && l.find_first_of("abcdefghijklmnopqrstuvwxyz_") != std::string::npos) continue;  // header
      return absl::InvalidArgumentError(
          absl::StrCat(path, " line ", line_number, ": expected ", format, ", got '", l, "'"));
    }
    rows.push_back(std::move(v));
  }
  return rows;
}

v1::Pose PoseFromMmWxyz(const double* v) {
  v1::Pose pose;
  for (int i = 0; i < 3; ++i) pose.add_position_m(v[i] * 1e-3);
  for (int i = 3; i < 7; ++i) pose.add_quaternion_wxyz(v[i]);
  return pose;
}

absl::StatusOr<std::vector<double>> ParseNumbers(const std::string& text, size_t count, const std::string& what,
                                                 const std::string& format) {
  std::vector<double> v;
  for (const std::string& field : std::vector<std::string>(absl::StrSplit(text, ','))) {
    char* end = nullptr;
    const double x = std::strtod(field.c_str(), &end);
    if (end == field.c_str() || (*end != '\0' && *end != ' ')) {
      return absl::InvalidArgumentError(absl::StrCat(what, " must look like ", format, ", got '", text, "'"));
    }
    v.push_back(x);
  }
  if (v.size() != count) {
    return absl::InvalidArgumentError(absl::StrCat(what, " must look like ", format, ", got '", text, "'"));
  }
  return v;
}

absl::StatusOr<v1::Pose> ParsePoseMmWxyz(const std::string& text, const std::string& what) {
  absl::StatusOr<std::vector<double>> v = ParseNumbers(text, 7, what, "x_mm,y_mm,z_mm,qw,qx,qy,qz");
  if (!v.ok()) return v.status();
  return PoseFromMmWxyz(v->data());
}

absl::StatusOr<v1::Pose> ParsePoseMmOrMatrixMm(const std::string& text, const std::string& what) {
  const std::string format =
      "x_mm,y_mm,z_mm,qw,qx,qy,qz or the 16 numbers of a 4x4 matrix row by row (translation in mm)";
  const size_t count = std::count(text.begin(), text.end(), ',') + 1;
  absl::StatusOr<std::vector<double>> v = ParseNumbers(text, count == 16 ? 16 : 7, what, format);
  if (!v.ok()) return v.status();
  for (double x : *v) {
    if (!std::isfinite(x)) {
      return absl::InvalidArgumentError(absl::StrCat(what, ": every number must be finite, got '", text, "'"));
    }
  }
  if (count == 7) {
    const Eigen::Vector4d q((*v)[3], (*v)[4], (*v)[5], (*v)[6]);
    if (std::abs(q.norm() - 1.0) > 1e-4) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, ": the quaternion qw,qx,qy,qz must have norm 1, got ", q.norm()));
    }
    return PoseFromMmWxyz(v->data());
  }
  const Eigen::Matrix<double, 4, 4, Eigen::RowMajor> m(v->data());
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-4 || R.determinant() < 0 ||
      !m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1))) {
    return absl::InvalidArgumentError(absl::StrCat(
        what, ": the 4x4 matrix must be rigid (an orthonormal rotation with determinant +1, last row 0,0,0,1)"));
  }
  const Eigen::Quaterniond q = Eigen::Quaterniond(R).normalized();
  const double pose[7] = {m(0, 3), m(1, 3), m(2, 3), q.w(), q.x(), q.y(), q.z()};
  return PoseFromMmWxyz(pose);
}

absl::StatusOr<v1::PointCloud> LoadPackedCloud(const std::string& path, const std::string& units) {
  absl::StatusOr<v1::LengthUnit> unit = ParseLengthUnit(units);
  if (!unit.ok()) return unit.status();
  absl::StatusOr<LoadedCloud> loaded = LoadCloudFile(path, 1.0);  // sent in its own unit
  if (!loaded.ok()) return loaded.status();
  v1::PointCloud cloud;
  cloud.set_points_xyz_f32(PackXyz(loaded->cloud.points));
  if (loaded->cloud.has_normals()) cloud.set_normals_xyz_f32(PackXyz(loaded->cloud.normals));
  cloud.set_unit(*unit);
  return cloud;
}

absl::StatusOr<std::vector<v1::PixelToPlanePair>> ReadPixelPairsCsv(const std::string& path) {
  absl::StatusOr<std::vector<std::vector<double>>> rows = ReadNumberCsv(path, 4, "u_px,v_px,x_mm,y_mm");
  if (!rows.ok()) return rows.status();
  std::vector<v1::PixelToPlanePair> pairs;
  for (const auto& v : *rows) {
    v1::PixelToPlanePair p;
    p.set_u_px(v[0]);
    p.set_v_px(v[1]);
    p.set_x_mm(v[2]);
    p.set_y_mm(v[3]);
    pairs.push_back(p);
  }
  return pairs;
}

absl::StatusOr<std::vector<v1::SensorWorldPair>> ReadSensorWorldPairsCsv(const std::string& path) {
  absl::StatusOr<std::vector<std::vector<double>>> rows =
      ReadNumberCsv(path, 6, "sensor_x_mm,sensor_y_mm,sensor_z_mm,world_x_mm,world_y_mm,world_z_mm");
  if (!rows.ok()) return rows.status();
  std::vector<v1::SensorWorldPair> pairs;
  for (const auto& v : *rows) {
    v1::SensorWorldPair p;
    p.set_sensor_x_mm(v[0]);
    p.set_sensor_y_mm(v[1]);
    p.set_sensor_z_mm(v[2]);
    p.set_world_x_mm(v[3]);
    p.set_world_y_mm(v[4]);
    p.set_world_z_mm(v[5]);
    pairs.push_back(p);
  }
  return pairs;
}

namespace {

// The wire fields are x_wo / x_wt whatever the frame (API compatibility); the JSON names a pose by its actual
// frame: X_SO and X_ST when the reply is in the sensor frame S (no cell).
void NamePosesByFrame(const std::string& frame, nlohmann::json* json) {
  if (frame.empty() || frame == "W") return;
  const std::string part_pose = "X_" + frame + "O", tcp_pose = "X_" + frame + "T";
  auto rename = [](nlohmann::json& item, const char* from, const std::string& to) {
    if (!item.contains(from)) return;
    item[to] = std::move(item[from]);
    item.erase(from);
  };
  for (const char* list : {"detections", "grasps", "rejections"}) {
    if (!json->contains(list)) continue;
    for (nlohmann::json& item : (*json)[list]) {
      rename(item, "X_WO", part_pose);
      rename(item, "X_WT", tcp_pose);
    }
  }
}

}  // namespace

nlohmann::json PickReplyJson(const v1::PlanPicksResponse& reply) {
  v1::PlanPicksResponse copy = reply;
  copy.clear_debug_png();
  copy.clear_timings();
  nlohmann::json json = ToJson(copy);
  NamePosesByFrame(reply.frame(), &json);
  if (json.contains("rejections")) {
    json["rejected"] = json["rejections"];
    json.erase("rejections");
  } else {
    json["rejected"] = nlohmann::json::array();
  }
  for (const char* key : {"detections", "grasps"}) {
    if (!json.contains(key)) json[key] = nlohmann::json::array();
  }
  nlohmann::json timing = nlohmann::json::object();
  for (const v1::StageTiming& t : reply.timings()) {
    timing[t.stage()] = google::protobuf::util::TimeUtil::DurationToNanoseconds(t.duration()) * 1e-6;
  }
  json["timing_ms"] = timing;
  return json;
}

namespace {

struct PickArgs {
  std::string cell, part, gripper, image, cloud, cloud_units = "m", depth, intrinsics, debug_png, x_we_mm;
  int max_detections = 0;
};

// A 16-bit depth PNG with its intrinsics JSON {fx_px,fy_px,cx_px,cy_px,depth_scale_m}.
absl::Status FillDepthImage(const PickArgs& pa, v1::DepthImage* d) {
  absl::StatusOr<std::string> bytes = ReadFileBytes(pa.depth);
  if (!bytes.ok()) return bytes.status();
  if (pa.intrinsics.empty()) return absl::InvalidArgumentError("--depth needs --intrinsics");
  absl::StatusOr<std::string> text = ReadFileBytes(pa.intrinsics);
  if (!text.ok()) return text.status();
  const nlohmann::json k = nlohmann::json::parse(*text, nullptr, false);
  if (k.is_discarded() || !k.contains("fx_px") || !k.contains("depth_scale_m")) {
    return absl::InvalidArgumentError(pa.intrinsics + ": expected {fx_px,fy_px,cx_px,cy_px,depth_scale_m}");
  }
  d->set_data(std::move(*bytes));
  d->set_fx_px(k.value("fx_px", 0.0));
  d->set_fy_px(k.value("fy_px", 0.0));
  d->set_cx_px(k.value("cx_px", 0.0));
  d->set_cy_px(k.value("cy_px", 0.0));
  d->set_depth_scale_m(k.value("depth_scale_m", 0.0));
  return absl::OkStatus();
}

// The PlanPicks request of `binpick pick`: exactly one of image, cloud, depth image.
absl::StatusOr<v1::PlanPicksRequest> PickRequest(const PickArgs& pa) {
  v1::PlanPicksRequest req;
  if (!pa.x_we_mm.empty()) {
    absl::StatusOr<v1::Pose> X_WE = ParsePoseMmOrMatrixMm(pa.x_we_mm, "--x-we-mm");
    if (!X_WE.ok()) return X_WE.status();
    *req.mutable_x_we() = *X_WE;
  }
  if ((!pa.image.empty()) + (!pa.cloud.empty()) + (!pa.depth.empty()) != 1) {
    return absl::InvalidArgumentError("give exactly one of --image, --cloud, --depth");
  }
  req.set_cell(Named("cells", pa.cell));
  req.set_part(Named("parts", pa.part));
  req.set_gripper(Named("grippers", pa.gripper));
  req.set_max_detections(pa.max_detections);
  req.set_debug_png(!pa.debug_png.empty());
  if (!pa.image.empty()) {
    absl::StatusOr<std::string> bytes = ReadFileBytes(pa.image);
    if (!bytes.ok()) return bytes.status();
    req.mutable_image()->set_data(std::move(*bytes));
  } else if (!pa.cloud.empty()) {
    absl::StatusOr<v1::PointCloud> cloud = LoadPackedCloud(pa.cloud, pa.cloud_units);  // sent in its own unit
    if (!cloud.ok()) return cloud.status();
    *req.mutable_cloud() = std::move(*cloud);
  } else {
    const absl::Status depth = FillDepthImage(pa, req.mutable_depth_image());
    if (!depth.ok()) return depth;
  }
  return req;
}

// binpick pick: one PlanPicks (image, depth image or cloud) and its ranked grasps.
void AddPickCommand(CLI::App& app, const ClientOptions* options, const bool* json, int* exit_code) {
  auto pa = std::make_shared<PickArgs>();
  CLI::App* pick = app.add_subcommand("pick", "plan picks: image + part + cell -> detections and ranked grasps");
  pick->add_option("--cell", pa->cell, "cell id or cells/ID (2D: required; 3D: without it poses are in the sensor frame)");
  pick->add_option("--part", pa->part, "part id (default: the cell's default part)");
  pick->add_option("--gripper", pa->gripper, "gripper id (default: the cell's default gripper)");
  pick->add_option("--image", pa->image, "PNG or JPEG camera image (2D path)");
  pick->add_option("--cloud", pa->cloud, "PLY or PCD point cloud in the sensor frame (3D path)");
  pick->add_option("--cloud-units", pa->cloud_units, "units of --cloud: m|mm")->capture_default_str();
  pick->add_option("--depth", pa->depth, "16-bit depth PNG (3D path); needs --intrinsics");
  pick->add_option("--intrinsics", pa->intrinsics,
                   "JSON {fx_px,fy_px,cx_px,cy_px,depth_scale_m} (binpick-synth bin writes it beside the PNG)");
  pick->add_option("--max-detections,--max-instances", pa->max_detections,
                   "most parts to report (default 8 images, 4 clouds)");
  pick->add_option("--debug-png", pa->debug_png, "write the annotated image here");
  pick->add_option("--x-we-mm", pa->x_we_mm,
                   "eye-in-hand cells: flange pose in world at capture X_WE, 'x_mm,y_mm,z_mm,qw,qx,qy,qz' or a 4x4 "
                   "matrix of 16 numbers row by row, translation in mm");
  pick->callback([=]() {
    const absl::StatusOr<v1::PlanPicksRequest> req = PickRequest(*pa);
    if (!req.ok()) { *exit_code = ReportLocal(req.status()); return; }
    Client client(*options);
    v1::PlanPicksResponse reply;
    const grpc::Status status = client.picks().PlanPicks(client.NewContext().get(), *req, &reply);
    if (!status.ok()) {
      *exit_code = ReportGrpc(status);
      return;
    }
    if (!pa->debug_png.empty()) {
      std::ofstream(pa->debug_png, std::ios::binary) << reply.debug_png();
    }
    if (*json) {
      std::cout << PickReplyJson(reply).dump(2) << "\n";
    } else {
      PrintPickSummary(reply);
      if (!pa->debug_png.empty()) std::printf("  debug picture: %s\n", pa->debug_png.c_str());
    }
  });
}

// binpick stats: the pick outcomes a cell reported.
void AddStatsCommand(CLI::App& app, const ClientOptions* options, const bool* json, int* exit_code) {
  auto stats_cell = std::make_shared<std::string>();
  CLI::App* stats = app.add_subcommand("stats", "pick outcomes reported by a cell: attempts and success rates");
  stats->add_option("--cell", *stats_cell, "cell id or cells/ID")->required();
  stats->callback([=]() {
    v1::GetPickStatsRequest req;
    req.set_cell(Named("cells", *stats_cell));
    Client client(*options);
    v1::PickStats reply;
    const grpc::Status status = client.picks().GetPickStats(client.NewContext().get(), req, &reply);
    if (!status.ok()) {
      *exit_code = ReportGrpc(status);
      return;
    }
    if (*json) {
      std::cout << ToJson(reply).dump(2) << "\n";
      return;
    }
    std::printf("%s: %lld attempts, %lld successes (%.1f %%)\n", reply.cell().c_str(),
                static_cast<long long>(reply.attempts()), static_cast<long long>(reply.successes()),
                100.0 * reply.success_rate());
    for (const v1::GraspPointStats& g : reply.grasp_points()) {
      std::printf("  %-24s %-18s %5lld / %-5lld %.1f %%\n", g.part().c_str(), g.grasp_point().c_str(),
                  static_cast<long long>(g.successes()), static_cast<long long>(g.attempts()), 100.0 * g.success_rate());
    }
  });
}

// A calibration id from its kind and the UTC time, when the user gave none.
std::string DefaultCalibrationId(const std::string& given, const std::string& prefix) {
  if (!given.empty()) return given;
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof(stamp), "%Y%m%d-%H%M%S", std::gmtime(&now));
  return prefix + "-" + stamp;
}

struct PointsArgs {
  std::string cell, id, pairs, note, cloud, cloud_units = "m", x_wp;
  double threshold_mm = 0.0;
  bool inactive = false;
};

// The measurement of `calibrate points` / `calibrate verify`: point pairs, or the sphere pattern in a cloud + X_WP.
absl::StatusOr<v1::SolveSensorToWorldRequest> SensorToWorldRequest(const PointsArgs& pt) {
  v1::SolveSensorToWorldRequest req;
  req.set_parent(Named("cells", pt.cell));
  req.set_calibration_id(DefaultCalibrationId(pt.id, "sensor-to-world"));
  req.set_inlier_threshold_mm(pt.threshold_mm);
  req.set_leave_inactive(pt.inactive);
  req.set_note(pt.note);
  if (!pt.cloud.empty() || !pt.x_wp.empty()) {
    if (pt.cloud.empty() || pt.x_wp.empty() || !pt.pairs.empty()) {
      return absl::InvalidArgumentError("give --pairs, or --cloud with --x-wp");
    }
    absl::StatusOr<v1::Pose> X_WP = ParsePoseMmWxyz(pt.x_wp, "--x-wp");
    if (!X_WP.ok()) return X_WP.status();
    *req.mutable_x_wp() = *X_WP;
    absl::StatusOr<v1::PointCloud> cloud = LoadPackedCloud(pt.cloud, pt.cloud_units);
    if (!cloud.ok()) return cloud.status();
    *req.mutable_pattern_cloud() = std::move(*cloud);
    return req;
  }
  if (pt.pairs.empty()) return absl::InvalidArgumentError("give --pairs, or --cloud with --x-wp");
  absl::StatusOr<std::vector<v1::SensorWorldPair>> pairs = ReadSensorWorldPairsCsv(pt.pairs);
  if (!pairs.ok()) return pairs.status();
  for (const auto& p : *pairs) *req.add_pairs() = p;
  return req;
}

void PrintCalibration(const v1::Calibration& reply, const bool json, const char* of_what) {
  if (json) {
    std::cout << ToJson(reply).dump(2) << "\n";
    return;
  }
  std::printf("%s revision %lld %s: rms %.3f mm, %d inliers of %d %s\n", reply.name().c_str(),
              static_cast<long long>(reply.revision()), reply.active() ? "active" : "inactive", reply.rms_mm(),
              reply.inlier_count(), reply.residuals_mm_size(), of_what);
}

// binpick calibrate points / verify: sensor -> world from pattern points, and its drift.
void AddSensorToWorldCommands(CLI::App* calibrate, const ClientOptions* options, const bool* json, int* exit_code) {
  auto pt = std::make_shared<PointsArgs>();
  CLI::App* points = calibrate->add_subcommand("points", "sensor -> world from >= 3 pattern points (RANSAC)");
  CLI::App* verify = calibrate->add_subcommand("verify", "measure again: drift of the active sensor -> world");
  for (CLI::App* cmd : {points, verify}) {
    cmd->add_option("--cell", pt->cell, "cell id or cells/ID")->required();
    CLI::Option* pairs = cmd->add_option(
        "--pairs", pt->pairs, "CSV: sensor_x_mm,sensor_y_mm,sensor_z_mm,world_x_mm,world_y_mm,world_z_mm a line");
    if (cmd == points) pairs->required();
    cmd->add_option("--inlier-threshold-mm", pt->threshold_mm, "RANSAC inlier threshold, mm (default 2)");
  }
  // verify can measure the sphere pattern in a cloud instead (with the taught X_WP), as `calibrate pattern`.
  verify->add_option("--cloud", pt->cloud, "PLY or PCD cloud of the sphere pattern, sensor frame (instead of --pairs)");
  verify->add_option("--cloud-units", pt->cloud_units, "units of --cloud: m|mm")->capture_default_str();
  verify->add_option("--x-wp", pt->x_wp, "with --cloud: taught pattern user frame 'x_mm,y_mm,z_mm,qw,qx,qy,qz'");
  points->add_option("--id", pt->id, "calibration id (default: sensor-to-world-<UTC time>)");
  points->add_flag("--inactive", pt->inactive, "store without making it the active one");
  points->add_option("--note", pt->note, "free text stored with it");
  points->callback([=]() {
    absl::StatusOr<v1::SolveSensorToWorldRequest> req = SensorToWorldRequest(*pt);
    if (!req.ok()) { *exit_code = ReportLocal(req.status()); return; }
    Client client(*options);
    v1::Calibration reply;
    const grpc::Status status = client.calibrations().SolveSensorToWorld(client.NewContext().get(), *req, &reply);
    if (!status.ok()) {
      *exit_code = ReportGrpc(status);
      return;
    }
    PrintCalibration(reply, *json, "points");
  });
  verify->callback([=]() {
    absl::StatusOr<v1::SolveSensorToWorldRequest> req = SensorToWorldRequest(*pt);
    if (!req.ok()) { *exit_code = ReportLocal(req.status()); return; }
    v1::VerifySensorToWorldRequest verify_req;
    *verify_req.mutable_measurement() = *req;
    Client client(*options);
    v1::CalibrationDrift reply;
    const grpc::Status status =
        client.calibrations().VerifySensorToWorld(client.NewContext().get(), verify_req, &reply);
    if (!status.ok()) {
      *exit_code = ReportGrpc(status);
      return;
    }
    if (*json) {
      std::cout << ToJson(reply).dump(2) << "\n";
    } else {
      std::printf("%s (revision %lld): sensor moved %.3f mm, turned %.4f deg; bin points move up to %.3f mm%s\n",
                  reply.calibration().c_str(), static_cast<long long>(reply.calibration_revision()),
                  reply.translation_mm(), reply.rotation_deg(), reply.max_displacement_mm(),
                  reply.alarm() ? "  ALARM: recalibrate" : "");
    }
    if (reply.alarm()) *exit_code = 20;  // documented: drift alarm
  });
}

struct HomographyArgs {
  std::string cell, id, pairs, checkerboard, inner_corners, corners_mm, note;
  double plane_z_mm = 0.0, square_mm = 0.0;
  bool inactive = false;
};

// The checkerboard target of `calibrate homography --checkerboard`: image, inner corners, outer corners in mm.
absl::Status FillCheckerboard(const HomographyArgs& ca, v1::CheckerboardTarget* board) {
  absl::StatusOr<std::string> image = ReadFileBytes(ca.checkerboard);
  if (!image.ok()) return image.status();
  board->set_image(std::move(*image));
  int nx = 0, ny = 0;
  if (std::sscanf(ca.inner_corners.c_str(), "%dx%d", &nx, &ny) != 2) {
    return absl::InvalidArgumentError("--inner-corners must look like 9x6");
  }
  board->set_inner_corners_x(nx);
  board->set_inner_corners_y(ny);
  board->set_square_size_mm(ca.square_mm);
  for (const std::string& corner : std::vector<std::string>(absl::StrSplit(ca.corners_mm, ';', absl::SkipEmpty()))) {
    double x = 0, y = 0;
    if (std::sscanf(corner.c_str(), "%lf,%lf", &x, &y) != 2) {
      return absl::InvalidArgumentError("--corners-mm must look like 'x,y;x,y;x,y;x,y'");
    }
    v1::PixelToPlanePair* p = board->add_outer_corners();
    p->set_x_mm(x);
    p->set_y_mm(y);
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::SolveHomographyRequest> HomographyRequest(const HomographyArgs& ca) {
  v1::SolveHomographyRequest req;
  req.set_parent(Named("cells", ca.cell));
  req.set_calibration_id(DefaultCalibrationId(ca.id, "homography"));
  req.set_plane_z_m(ca.plane_z_mm * 1e-3);
  req.set_leave_inactive(ca.inactive);
  req.set_note(ca.note);
  if (ca.pairs.empty() == ca.checkerboard.empty()) {
    return absl::InvalidArgumentError("give either --pairs or --checkerboard");
  }
  if (ca.pairs.empty()) {
    const absl::Status board = FillCheckerboard(ca, req.mutable_checkerboard());
    if (!board.ok()) return board;
    return req;
  }
  absl::StatusOr<std::vector<v1::PixelToPlanePair>> pairs = ReadPixelPairsCsv(ca.pairs);
  if (!pairs.ok()) return pairs.status();
  for (const auto& p : *pairs) *req.add_pairs() = p;
  return req;
}

// binpick calibrate homography: image -> robot plane.
void AddHomographyCommand(CLI::App* calibrate, const ClientOptions* options, const bool* json, int* exit_code) {
  auto ca = std::make_shared<HomographyArgs>();
  CLI::App* homography = calibrate->add_subcommand("homography", "image -> robot plane from point pairs or a checkerboard");
  homography->add_option("--cell", ca->cell, "cell id or cells/ID")->required();
  homography->add_option("--id", ca->id, "calibration id (default: homography-<UTC time>)");
  homography->add_option("--pairs", ca->pairs, "CSV: one u_px,v_px,x_mm,y_mm a line (>= 4 lines)");
  homography->add_option("--checkerboard", ca->checkerboard, "PNG/JPEG image of a checkerboard on the plane");
  homography->add_option("--inner-corners", ca->inner_corners, "checkerboard inner corners, e.g. 9x6");
  homography->add_option("--corners-mm", ca->corners_mm,
                         "robot x,y (mm) of the 4 outer inner corners: 'UL;UR;BL;BR' as 'x,y;x,y;x,y;x,y'");
  homography->add_option("--square-mm", ca->square_mm, "checkerboard square size, mm (0 = from the corners)");
  homography->add_option("--plane-z-mm", ca->plane_z_mm, "height of the picking plane in world, mm");
  homography->add_flag("--inactive", ca->inactive, "store without making it the active homography");
  homography->add_option("--note", ca->note, "free text stored with it");
  homography->callback([=]() {
    absl::StatusOr<v1::SolveHomographyRequest> req = HomographyRequest(*ca);
    if (!req.ok()) { *exit_code = ReportLocal(req.status()); return; }
    Client client(*options);
    v1::Calibration reply;
    const grpc::Status status = client.calibrations().SolveHomography(client.NewContext().get(), *req, &reply);
    if (!status.ok()) {
      *exit_code = ReportGrpc(status);
      return;
    }
    PrintCalibration(reply, *json, "pairs");
  });
}

// binpick calibrate: solve, verify and store a calibration of a cell.
void AddCalibrateCommand(CLI::App& app, const ClientOptions* options, const bool* json, int* exit_code) {
  CLI::App* calibrate = app.add_subcommand("calibrate", "solve and store a calibration of a cell")->require_subcommand(1);
  AddSensorToWorldCommands(calibrate, options, json, exit_code);
  AddHomographyCommand(calibrate, options, json, exit_code);
}

}  // namespace

void AddPickCommands(CLI::App& app, const ClientOptions* options, const bool* json, int* exit_code) {
  AddPickCommand(app, options, json, exit_code);
  AddStatsCommand(app, options, json, exit_code);
  AddCalibrateCommand(app, options, json, exit_code);
}

}  // namespace binpick::client
