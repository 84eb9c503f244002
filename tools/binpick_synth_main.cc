// binpick-synth: synthetic sensor data for demos and manual tests (same renderers the tests use).
//   binpick-synth conveyor --shape l_pipe_joint --lamps 1 --time night --parts 3 --seed 7 --out img.png
//   (--touching-pairs N [--contact]: also N pairs of parts lying against each other, issue 17)
// prints the ground truth (robot plane, through the seed's calibration) as JSON.

#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "engine/common/file_contents.h"
#include "engine/mesh/mesh_import.h"
#include "engine/sim/depth_png_files.h"
#include "engine/sim/planar_part_shapes.h"
#include "engine/sim/synthetic_bin.h"
#include "engine/sim/synthetic_conveyor_image.h"

namespace {

// Pose as {"position_m": [x, y, z], "quaternion_wxyz": [w, x, y, z]}.
nlohmann::json PoseJson(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.rotation());
  return nlohmann::json{{"position_m", {X.translation().x(), X.translation().y(), X.translation().z()}},
                        {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
}

// `binpick-synth bin`: drops `instances` parts of the mesh (units mm|m) into the default bin, writes the depth PNG
// and its intrinsics JSON, prints the ground truth. Exit code.
int WriteBin(const std::string& mesh_path, const std::string& units, int instances, uint32_t seed,
             const std::string& depth_out) {
  absl::StatusOr<std::string> bytes = binpick::ReadFileContents(mesh_path);
  if (!bytes.ok()) {
    std::fprintf(stderr, "binpick-synth: %s\n", std::string(bytes.status().message()).c_str());
    return 2;
  }
  const std::string ext = mesh_path.substr(mesh_path.find_last_of('.') + 1);
  binpick::MeshFileFormat format = binpick::MeshFileFormat::kObj;
  if (ext == "stl") format = binpick::MeshFileFormat::kStl;
  if (ext == "ply") format = binpick::MeshFileFormat::kPly;
  if (ext == "off") format = binpick::MeshFileFormat::kOff;
  auto mesh_O = binpick::ImportMesh(*bytes, format, units == "mm" ? 1e-3 : 1.0);
  if (!mesh_O.ok()) {
    std::fprintf(stderr, "binpick-synth: %s\n", std::string(mesh_O.status().message()).c_str());
    return 2;
  }
  binpick::SyntheticBinParams params;
  params.seed = seed;
  params.num_instances = instances;
  auto scene = binpick::MakeSyntheticBinScene(*mesh_O, params);
  if (!scene.ok()) {
    std::fprintf(stderr, "binpick-synth: %s\n", std::string(scene.status().message()).c_str());
    return 2;
  }
  if (absl::Status s = binpick::WriteDepthPngWithIntrinsics(*scene, depth_out); !s.ok()) {
    std::fprintf(stderr, "binpick-synth: %s\n", std::string(s.message()).c_str());
    return 2;
  }
  nlohmann::json truth = nlohmann::json::array();
  for (const auto& inst : scene->instances) {
    truth.push_back({{"X_WO", PoseJson(inst.X_WO)}, {"visible_fraction", inst.visible_fraction}});
  }
  std::cout << nlohmann::json{{"depth", depth_out}, {"X_WS", PoseJson(scene->X_WS)}, {"X_WB", PoseJson(scene->X_WB)},
                              {"bin_inner_size_m", {0.40, 0.30, 0.20}}, {"instances", truth}}.dump(2) << "\n";
  return 0;
}

// `binpick-synth conveyor`: renders one belt image with `params`, writes it to `out`, prints the ground truth.
// Exit code.
int WriteConveyor(const std::string& shape_name, const binpick::SyntheticConveyorParams& params, uint32_t seed,
                  const std::string& out) {
  const binpick::PlanarShape* shape = nullptr;
  const std::vector<binpick::PlanarShape> shapes = binpick::MakeAllPlanarTestShapes();
  for (const auto& s : shapes) {
    if (s.name == shape_name) shape = &s;
  }
  if (shape == nullptr) {
    std::fprintf(stderr, "binpick-synth: unknown shape '%s'\n", shape_name.c_str());
    return 2;
  }
  absl::StatusOr<binpick::SyntheticConveyorImage> image = binpick::RenderSyntheticConveyorImage(*shape, params, seed);
  if (!image.ok()) {
    std::fprintf(stderr, "binpick-synth: %s\n", std::string(image.status().message()).c_str());
    return 2;
  }
  if (!cv::imwrite(out, image->gray)) {
    std::fprintf(stderr, "binpick-synth: cannot write %s\n", out.c_str());
    return 2;
  }
  nlohmann::json truth = nlohmann::json::array();
  for (const auto& p : image->parts) {
    truth.push_back({{"x_mm", p.pose_W.x_m * 1e3}, {"y_mm", p.pose_W.y_m * 1e3},
                     {"yaw_deg", p.pose_W.yaw_rad * 180.0 / M_PI}, {"u_px", p.pose_I.p_I.x},
                     {"v_px", p.pose_I.p_I.y}, {"mirrored", p.mirrored}, {"neighbour", p.neighbour},
                     {"gap_to_neighbour_mm", p.gap_to_neighbour_m * 1e3}});
  }
  std::cout << nlohmann::json{{"image", out}, {"shape", shape_name}, {"parts", truth}}.dump(2) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"binpick-synth: synthetic sensor data"};
  app.require_subcommand(1);
  CLI::App* conveyor = app.add_subcommand("conveyor", "a 640x480 gray conveyor image (seed 001 lighting)");
  std::string shape_name = "l_pipe_joint", time = "day", out;
  int lamps = 4, parts = 1, touching_pairs = 0;
  uint32_t seed = 1;
  bool mirrored = false, contact = false;
  conveyor->add_option("--shape", shape_name, "l_pipe_joint | t_bracket | notched_washer")->capture_default_str();
  conveyor->add_option("--lamps", lamps, "fluorescent lamps on, 1..4")->capture_default_str();
  conveyor->add_option("--time", time, "day | noon | night")->capture_default_str();
  conveyor->add_option("--parts", parts, "parts on the belt")->capture_default_str();
  conveyor->add_option("--seed", seed, "random seed (same seed, same image)")->capture_default_str();
  conveyor->add_flag("--mirrored", mirrored, "parts may lie on either face");
  conveyor->add_option("--out", out, "PNG file to write")->required();
  conveyor->add_option("--touching-pairs", touching_pairs, "pairs of parts lying against each other, besides --parts")
      ->capture_default_str();
  conveyor->add_flag("--contact", contact, "the touching pairs are in contact (else 0-2 mm apart)");
  CLI::App* bin = app.add_subcommand("bin", "a bin of dropped parts as a 16-bit depth PNG + intrinsics JSON");
  std::string mesh_path, units = "mm", depth_out;
  int instances = 8;
  uint32_t bin_seed = 1;
  bin->add_option("--mesh", mesh_path, "part mesh (.obj .stl .ply ...)")->required();
  bin->add_option("--units", units, "mesh units: mm|m")->capture_default_str();
  bin->add_option("--instances", instances, "parts to drop")->capture_default_str();
  bin->add_option("--seed", bin_seed, "random seed")->capture_default_str();
  bin->add_option("--out", depth_out, "depth PNG to write (intrinsics JSON beside it)")->required();
  CLI11_PARSE(app, argc, argv);

  if (bin->parsed()) return WriteBin(mesh_path, units, instances, bin_seed, depth_out);
  binpick::SyntheticConveyorParams params;
  params.lamps = lamps;
  params.num_parts = parts;
  params.allow_mirrored = mirrored;
  params.conditions.touching_pairs = touching_pairs;
  params.conditions.contact = contact;
  if (time == "day") params.time_of_day = binpick::TimeOfDay::kDay;
  else if (time == "noon") params.time_of_day = binpick::TimeOfDay::kNoon;
  else if (time == "night") params.time_of_day = binpick::TimeOfDay::kNight;
  else {
    std::fprintf(stderr, "binpick-synth: --time must be day, noon or night\n");
    return 2;
  }
  return WriteConveyor(shape_name, params, seed, out);
}
