#include "clients/cpp/calibrate_commands.h"

#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "clients/cpp/json_format.h"
#include "clients/cpp/pick_commands.h"

namespace binpick::client {
namespace {

namespace v1 = binpick::v1;

std::string CellName(const std::string& id_or_name) {
  if (id_or_name.empty() || id_or_name.rfind("cells/", 0) == 0) return id_or_name;
  return "cells/" + id_or_name;
}

std::string DefaultId(const std::string& id, const char* prefix) {
  if (!id.empty()) return id;
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof(stamp), "%Y%m%d-%H%M%S", std::gmtime(&now));
  return std::string(prefix) + stamp;
}

int ReportGrpcError(const grpc::Status& status) {
  std::fprintf(stderr, "binpick: %s: %s\n", GrpcCodeName(status.error_code()), status.error_message().c_str());
  return static_cast<int>(status.error_code());
}

int ReportLocalError(const absl::Status& status) {
  std::fprintf(stderr, "binpick: %s\n", std::string(status.message()).c_str());
  return 2;
}

void PrintPosition(const char* label, const v1::Pose& pose) {
  const auto& p = pose.position_m();
  const auto& q = pose.quaternion_wxyz();
  if (p.size() != 3 || q.size() != 4) return;
  std::printf("  %s position [%.3f, %.3f, %.3f] mm, quaternion_wxyz [%.6f, %.6f, %.6f, %.6f]\n", label, p[0] * 1e3,
              p[1] * 1e3, p[2] * 1e3, q[0], q[1], q[2], q[3]);
}

}  // namespace

absl::StatusOr<std::vector<v1::HandEyeSample>> ReadHandEyeSamplesCsv(const std::string& path) {
  absl::StatusOr<std::vector<std::vector<double>>> rows = ReadNumberCsv(
      path, 14,
      "flange_x_mm,flange_y_mm,flange_z_mm,flange_qw,flange_qx,flange_qy,flange_qz,"
      "pattern_x_mm,pattern_y_mm,pattern_z_mm,pattern_qw,pattern_qx,pattern_qy,pattern_qz");
  if (!rows.ok()) return rows.status();
  std::vector<v1::HandEyeSample> samples;
  for (const std::vector<double>& v : *rows) {
    v1::HandEyeSample s;
    *s.mutable_x_we() = PoseFromMmWxyz(v.data());
    *s.mutable_x_sp() = PoseFromMmWxyz(v.data() + 7);
    samples.push_back(std::move(s));
  }
  return samples;
}

void AddCalibrateCommands(CLI::App* calibrate, const ClientOptions* options, const bool* json, int* exit_code) {
  // ---- areas: per-area sensor -> world ----
  struct AreasArgs {
    std::string cell, id, pairs, grid = "3x3", grid_min_mm, grid_max_mm, note;
    int min_points = 0;
    double threshold_mm = 0.0;
    bool inactive = false;
  };
  auto aa = std::make_shared<AreasArgs>();
  CLI::App* areas = calibrate->add_subcommand("areas", "per-area sensor -> world: one transform per area of a grid");
  areas->add_option("--cell", aa->cell, "cell id or cells/ID")->required();
  areas->add_option("--pairs", aa->pairs,
                    "CSV: sensor_x_mm,sensor_y_mm,sensor_z_mm,world_x_mm,world_y_mm,world_z_mm a line, covering "
                    "the bin")->required();
  areas->add_option("--grid", aa->grid, "areas along world X x world Y, e.g. 3x3")->capture_default_str();
  areas->add_option("--grid-min-mm", aa->grid_min_mm, "world 'x,y' of the grid's low corner (default: the bin's)");
  areas->add_option("--grid-max-mm", aa->grid_max_mm, "world 'x,y' of the grid's high corner (default: the bin's)");
  areas->add_option("--min-points", aa->min_points, "fewest points an area is fitted on (default 6)");
  areas->add_option("--inlier-threshold-mm", aa->threshold_mm, "RANSAC inlier threshold, mm (default 10)");
  areas->add_option("--id", aa->id, "calibration id (default: per-area-<UTC time>)");
  areas->add_flag("--inactive", aa->inactive, "store without making it the active one");
  areas->add_option("--note", aa->note, "free text stored with it");
  areas->callback([=]() {
    v1::SolvePerAreaRequest req;
    req.set_parent(CellName(aa->cell));
    req.set_calibration_id(DefaultId(aa->id, "per-area-"));
    int nx = 0, ny = 0;
    char tail = 0;
    if (std::sscanf(aa->grid.c_str(), "%dx%d%c", &nx, &ny, &tail) != 2) {
      *exit_code = ReportLocalError(absl::InvalidArgumentError("--grid must look like 3x3"));
      return;
    }
    req.set_areas_x(nx);
    req.set_areas_y(ny);
    auto corner = [&](const std::string& text, const char* flag,
                      google::protobuf::RepeatedField<double>* out) -> bool {
      if (text.empty()) return true;
      absl::StatusOr<std::vector<double>> v = ParseNumbers(text, 2, flag, "x_mm,y_mm");
      if (!v.ok()) { *exit_code = ReportLocalError(v.status()); return false; }
      for (double x : *v) out->Add(x);
      return true;
    };
    if (!corner(aa->grid_min_mm, "--grid-min-mm", req.mutable_grid_min_mm()) ||
        !corner(aa->grid_max_mm, "--grid-max-mm", req.mutable_grid_max_mm())) {
      return;
    }
    req.set_min_points_per_area(aa->min_points);
    req.set_inlier_threshold_mm(aa->threshold_mm);
    req.set_leave_inactive(aa->inactive);
    req.set_note(aa->note);
    absl::StatusOr<std::vector<v1::SensorWorldPair>> pairs = ReadSensorWorldPairsCsv(aa->pairs);
    if (!pairs.ok()) { *exit_code = ReportLocalError(pairs.status()); return; }
    for (const auto& p : *pairs) *req.add_pairs() = p;
    Client client(*options);
    v1::Calibration reply;
    const grpc::Status status = client.calibrations().SolvePerArea(client.NewContext().get(), req, &reply);
    if (!status.ok()) { *exit_code = ReportGrpcError(status); return; }
    if (*json) {
      std::cout << ToJson(reply).dump(2) << "\n";
      return;
    }
    std::printf("%s revision %lld %s: %dx%d areas, rms %.3f mm per area vs %.3f mm for one transform (%.1fx), "
                "%d inliers of %d points\n",
                reply.name().c_str(), static_cast<long long>(reply.revision()), reply.active() ? "active" : "inactive",
                reply.areas_x(), reply.areas_y(), reply.rms_mm(), reply.single_transform_rms_mm(),
                reply.rms_mm() > 0 ? reply.single_transform_rms_mm() / reply.rms_mm() : 0.0, reply.inlier_count(),
                reply.residuals_mm_size());
    for (int i = 0; i < reply.areas_size(); ++i) {
      const v1::AreaTransform& a = reply.areas(i);
      std::printf("  area (%d, %d) x [%.0f, %.0f] y [%.0f, %.0f] mm: %d own points, fitted on %d, rms %.3f mm\n",
                  i % reply.areas_x(), i / reply.areas_x(), a.min_m(0) * 1e3, a.max_m(0) * 1e3, a.min_m(1) * 1e3,
                  a.max_m(1) * 1e3, a.own_point_count(), a.used_point_count(), a.rms_mm());
    }
  });

  // ---- hand-eye ----
  struct HandEyeArgs {
    std::string cell, id, samples, mode, note;
    int shuffles = 0;
    bool inactive = false;
  };
  auto ha = std::make_shared<HandEyeArgs>();
  CLI::App* hand_eye = calibrate->add_subcommand("hand-eye", "hand-eye from robot flange poses + pattern poses");
  hand_eye->add_option("--cell", ha->cell, "cell id or cells/ID")->required();
  hand_eye->add_option("--samples", ha->samples,
                       "CSV, one station a line: flange x,y,z mm,qw,qx,qy,qz (X_WE), pattern x,y,z mm,qw,qx,qy,qz "
                       "(X_SP)")->required();
  hand_eye->add_option("--mode", ha->mode, "eye-to-hand (fixed sensor) or eye-in-hand (sensor on the flange)")
      ->required()
      ->check(CLI::IsMember({"eye-to-hand", "eye-in-hand"}));
  hand_eye->add_option("--shuffles", ha->shuffles, "re-solves in shuffled order for the spread (default 5)");
  hand_eye->add_option("--id", ha->id, "calibration id (default: hand-eye-<UTC time>)");
  hand_eye->add_flag("--inactive", ha->inactive, "store without making it the active one");
  hand_eye->add_option("--note", ha->note, "free text stored with it");
  hand_eye->callback([=]() {
    v1::SolveHandEyeRequest req;
    req.set_parent(CellName(ha->cell));
    req.set_calibration_id(DefaultId(ha->id, "hand-eye-"));
    req.set_mode(ha->mode == "eye-in-hand" ? v1::HAND_EYE_MODE_EYE_IN_HAND : v1::HAND_EYE_MODE_EYE_TO_HAND);
    req.set_shuffle_trials(ha->shuffles);
    req.set_leave_inactive(ha->inactive);
    req.set_note(ha->note);
    absl::StatusOr<std::vector<v1::HandEyeSample>> samples = ReadHandEyeSamplesCsv(ha->samples);
    if (!samples.ok()) { *exit_code = ReportLocalError(samples.status()); return; }
    for (const auto& s : *samples) *req.add_samples() = s;
    Client client(*options);
    v1::Calibration reply;
    const grpc::Status status = client.calibrations().SolveHandEye(client.NewContext().get(), req, &reply);
    if (!status.ok()) { *exit_code = ReportGrpcError(status); return; }
    if (*json) {
      std::cout << ToJson(reply).dump(2) << "\n";
      return;
    }
    const v1::HandEyeResult& h = reply.hand_eye();
    std::printf("%s revision %lld %s: %s (%s) over %d stations: residual rms %.3f mm / %.4f deg, shuffle spread "
                "%.4f mm / %.5f deg over %d shuffles\n",
                reply.name().c_str(), static_cast<long long>(reply.revision()), reply.active() ? "active" : "inactive",
                ha->mode.c_str(), h.method().c_str(), reply.inlier_count(), reply.rms_mm(), h.rms_deg(),
                h.shuffle_spread_mm(), h.shuffle_spread_deg(), h.shuffle_trials());
    if (reply.has_x_es()) PrintPosition("X_ES", reply.x_es());
    if (reply.has_x_ws()) PrintPosition("X_WS", reply.x_ws());
  });

  // ---- pattern: sensor -> world from the sphere pattern in a cloud ----
  struct PatternArgs {
    std::string cell, id, cloud, cloud_units = "m", x_wp, note;
    bool inactive = false;
  };
  auto pa = std::make_shared<PatternArgs>();
  CLI::App* pattern = calibrate->add_subcommand(
      "pattern", "sensor -> world from the sphere pattern in a cloud and its taught user frame X_WP");
  pattern->add_option("--cell", pa->cell, "cell id or cells/ID")->required();
  pattern->add_option("--cloud", pa->cloud, "PLY or PCD cloud of the pattern, sensor frame")->required();
  pattern->add_option("--cloud-units", pa->cloud_units, "units of --cloud: m|mm")->capture_default_str();
  pattern->add_option("--x-wp", pa->x_wp, "taught pattern user frame X_WP: 'x_mm,y_mm,z_mm,qw,qx,qy,qz'")->required();
  pattern->add_option("--id", pa->id, "calibration id (default: pattern-<UTC time>)");
  pattern->add_flag("--inactive", pa->inactive, "store without making it the active one");
  pattern->add_option("--note", pa->note, "free text stored with it");
  pattern->callback([=]() {
    v1::SolveSensorToWorldRequest req;
    req.set_parent(CellName(pa->cell));
    req.set_calibration_id(DefaultId(pa->id, "pattern-"));
    req.set_leave_inactive(pa->inactive);
    req.set_note(pa->note);
    absl::StatusOr<v1::Pose> X_WP = ParsePoseMmWxyz(pa->x_wp, "--x-wp");
    if (!X_WP.ok()) { *exit_code = ReportLocalError(X_WP.status()); return; }
    *req.mutable_x_wp() = *X_WP;
    absl::StatusOr<v1::PointCloud> cloud = LoadPackedCloud(pa->cloud, pa->cloud_units);
    if (!cloud.ok()) { *exit_code = ReportLocalError(cloud.status()); return; }
    *req.mutable_pattern_cloud() = std::move(*cloud);
    Client client(*options);
    v1::Calibration reply;
    const grpc::Status status = client.calibrations().SolveSensorToWorld(client.NewContext().get(), req, &reply);
    if (!status.ok()) { *exit_code = ReportGrpcError(status); return; }
    if (*json) {
      std::cout << ToJson(reply).dump(2) << "\n";
      return;
    }
    std::printf("%s revision %lld %s: %d of 6 spheres matched, rms %.3f mm\n", reply.name().c_str(),
                static_cast<long long>(reply.revision()), reply.active() ? "active" : "inactive",
                reply.inlier_count(), reply.rms_mm());
    PrintPosition("X_WS", reply.x_ws());
    PrintPosition("X_SP", reply.x_sp());
  });
}

}  // namespace binpick::client
