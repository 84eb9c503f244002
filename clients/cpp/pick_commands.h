#pragma once
// `binpick pick` and `binpick calibrate ...`: the compute commands of the CLI (formats in README).

#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "absl/status/statusor.h"

#include "clients/cpp/binpick_client.h"

namespace binpick::client {

// Adds the subcommands to `app`. They read connection settings from *options when they run, print JSON when
// *json is set and put their exit code (0, gRPC code, or 2 for local input errors) in *exit_code.
void AddPickCommands(CLI::App& app, const ClientOptions* options, const bool* json, int* exit_code);

// "NOT_FOUND" for grpc::StatusCode::NOT_FOUND, ...
const char* GrpcCodeName(grpc::StatusCode code);

// Reads lines of `columns` comma-separated numbers (blank lines, '#' comments and one header line are skipped);
// InvalidArgument naming the line and `format` otherwise.
absl::StatusOr<std::vector<std::vector<double>>> ReadNumberCsv(const std::string& path, int columns,
                                                              const std::string& format);

// Pose from 7 numbers: x, y, z in mm, then the unit quaternion qw, qx, qy, qz.
binpick::v1::Pose PoseFromMmWxyz(const double* v);

// `count` comma-separated numbers, or InvalidArgument "`what` must look like `format`".
absl::StatusOr<std::vector<double>> ParseNumbers(const std::string& text, size_t count, const std::string& what,
                                                 const std::string& format);

// "x,y,z,qw,qx,qy,qz" (position mm, unit quaternion) -> Pose in metres.
absl::StatusOr<binpick::v1::Pose> ParsePoseMmWxyz(const std::string& text, const std::string& what);

// A pose from "x,y,z,qw,qx,qy,qz" (position mm, unit quaternion) or from 16 numbers, a rigid 4x4 matrix row by row
// with its translation in mm -> Pose in metres. InvalidArgument naming `what` for anything else (NaN, a quaternion
// off norm 1, a matrix that is not a rotation with determinant +1 and last row 0,0,0,1).
absl::StatusOr<binpick::v1::Pose> ParsePoseMmOrMatrixMm(const std::string& text, const std::string& what);

// A PLY/PCD file as a packed cloud in the sensor frame, sent in its own unit ("m" or "mm", ...), with its normals
// when the file has them.
absl::StatusOr<binpick::v1::PointCloud> LoadPackedCloud(const std::string& path, const std::string& units);

// Reads "u_px,v_px,x_mm,y_mm" lines (blank lines, '#' comments and one header line are skipped).
absl::StatusOr<std::vector<binpick::v1::PixelToPlanePair>> ReadPixelPairsCsv(const std::string& path);

// Reads "sensor_x_mm,sensor_y_mm,sensor_z_mm,world_x_mm,world_y_mm,world_z_mm" lines (same rules).
absl::StatusOr<std::vector<binpick::v1::SensorWorldPair>> ReadSensorWorldPairsCsv(const std::string& path);

// The pick reply as the CLI prints it: {"status","detections","grasps","rejected","image_quality","timing_ms",..};
// poses named by the reply's frame: "X_WO"/"X_WT" in world, "X_SO"/"X_ST" in the sensor frame (no cell).
nlohmann::json PickReplyJson(const binpick::v1::PlanPicksResponse& reply);

}  // namespace binpick::client
