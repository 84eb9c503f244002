#include "clients/cell/synthetic_bin_source.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "engine/common/file_contents.h"
#include "engine/mesh/mesh_import.h"
#include "engine/sim/bin_depth_render.h"
#include "engine/sim/bin_drop.h"
#include "engine/sim/depth_png_files.h"
#include "engine/sim/pile_settling.h"
#include "nlohmann/json.hpp"

namespace binpick::cell {
namespace {


double PointSegmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

// Distance from p to the triangle (a, b, c): to its plane when p projects inside it, else to the nearest edge.
double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c) {
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double n2 = n.squaredNorm();
  if (n2 > 0) {
    const Eigen::Vector3d q = p - n * ((p - a).dot(n) / n2);  // projection onto the plane
    const bool inside = (b - a).cross(q - a).dot(n) >= 0 && (c - b).cross(q - b).dot(n) >= 0 &&
                        (a - c).cross(q - c).dot(n) >= 0;
    if (inside) return (p - q).norm();
  }
  return std::min({PointSegmentDistance(p, a, b), PointSegmentDistance(p, b, c), PointSegmentDistance(p, c, a)});
}

double PointMeshSurfaceDistance(const TriangleMesh& mesh, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : mesh.triangles) {
    best = std::min(best, PointTriangleDistance(p, mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]));
  }
  return best;
}

MeshFileFormat FormatOf(const std::string& path) {
  std::string ext = path.substr(path.find_last_of('.') + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == "stl") return MeshFileFormat::kStl;
  if (ext == "ply") return MeshFileFormat::kPly;
  if (ext == "off") return MeshFileFormat::kOff;
  return MeshFileFormat::kObj;
}

// The grasp rule in force, for Describe().
std::string GraspRuleText(const SyntheticBinOptions& o) {
  if (!o.gripper) return absl::StrFormat("grasp rule: the TCP within %.1f mm of a part", 1e3 * o.grasp_tolerance_m);
  if (o.gripper->kind == SimulatedGripper::Kind::kVacuum) {
    return absl::StrFormat("physical grasp rule: a %.0f mm cup's lip seals on the intended part within %.1f mm",
                           1e3 * o.gripper->cup_diameter_m, 1e3 * o.gripper->seal_tolerance_m);
  }
  return absl::StrFormat("physical grasp rule: fingers %.0f mm apart close on the intended part, nothing between",
                         2e3 * o.gripper->half_opening_m);
}

}  // namespace

absl::StatusOr<std::unique_ptr<SyntheticBinSource>> SyntheticBinSource::Create(const SyntheticBinOptions& options) {
  if (options.parts < 0) return absl::InvalidArgumentError("synthetic bin: parts must be >= 0");
  if (!(options.metres_per_unit > 0)) return absl::InvalidArgumentError("synthetic bin: units must be mm or m");
  if (!(options.grasp_tolerance_m >= 0)) return absl::InvalidArgumentError("synthetic bin: grasp_tolerance_m >= 0");
  if (options.mesh_path.empty()) return absl::InvalidArgumentError("synthetic bin: mesh (part mesh file) is required");
  const absl::StatusOr<std::string> bytes = ReadFileContents(options.mesh_path);
  if (!bytes.ok()) return absl::NotFoundError("synthetic bin: cannot read mesh " + options.mesh_path);
  absl::StatusOr<TriangleMesh> mesh_O = ImportMesh(*bytes, FormatOf(options.mesh_path), options.metres_per_unit);
  if (!mesh_O.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("synthetic bin: mesh ", options.mesh_path, ": ",
                                                   mesh_O.status().message()));
  }
  auto source = std::unique_ptr<SyntheticBinSource>(new SyntheticBinSource());
  source->options_ = options;
  source->mesh_O_ = std::move(*mesh_O);
  source->params_.seed = options.seed;
  source->params_.num_instances = options.parts;
  source->params_.bin_inner_size_m = options.bin_inner_size_m;
  source->params_.bin_wall_thickness_m = options.bin_wall_thickness_m;
  source->params_.X_WB = options.X_WB;
  source->params_.settle_tilt_max_rad = options.settle_tilt_max_rad;
  absl::StatusOr<SyntheticBinScene> scene = MakeSyntheticBinScene(source->mesh_O_, source->params_);
  if (!scene.ok()) return scene.status();
  source->scene_ = std::move(*scene);
  source->dropped_ = static_cast<int>(source->scene_.instances.size());
  source->removed_.assign(source->scene_.instances.size(), false);
  if (options.resettle) {
    // The drop lowers each part until it first touches something; a real pile then settles (parts tip off edges).
    if (absl::Status s = source->SettleRemaining(); !s.ok()) return s;
    source->drop_render_is_current_ = source->settled_moves_ == 0;
  }
  absl::StatusOr<EmbreeScene> part = EmbreeScene::Build({{&source->mesh_O_, Eigen::Isometry3d::Identity(), 0}});
  if (!part.ok()) return part.status();
  source->part_O_ = std::make_unique<EmbreeScene>(std::move(*part));
  return source;
}

int SyntheticBinSource::in_bin() const {
  return static_cast<int>(std::count(removed_.begin(), removed_.end(), false));
}

absl::StatusOr<std::optional<SensorFrame>> SyntheticBinSource::Next() {
  if (!settle_error_.ok()) return settle_error_;
  if (options_.X_ES) {
    if (!flange_) return absl::FailedPreconditionError("synthetic bin: the sensor rides on the flange (X_ES) but no "
                                                       "robot tells where the flange is");
    absl::StatusOr<Eigen::Isometry3d> X_WE = flange_();
    if (!X_WE.ok()) return X_WE.status();
    scene_.X_WS = *X_WE * *options_.X_ES;
    drop_render_is_current_ = false;  // the drop was rendered from elsewhere
  }
  cv::Mat depth, labels;
  const bool untouched = std::find(removed_.begin(), removed_.end(), true) == removed_.end();
  std::vector<int> index;  // rendered instance -> scene instance
  if (frames_ == 0 && untouched && drop_render_is_current_) {
    // The first scan is the drop's own render: the same image as `binpick-synth bin` with this seed.
    depth = scene_.depth_m;
    labels = scene_.instance_id;
    for (size_t i = 0; i < removed_.size(); ++i) index.push_back(static_cast<int>(i));
  } else {
    std::vector<Eigen::Isometry3d> X_WO;
    for (size_t i = 0; i < removed_.size(); ++i) {
      if (removed_[i]) continue;
      X_WO.push_back(scene_.instances[i].X_WO);
      index.push_back(static_cast<int>(i));
    }
    if (absl::Status s = RenderBinDepth(mesh_O_, scene_.bin_mesh_W, X_WO, scene_.camera, scene_.X_WS, params_,
                                               options_.seed * 7919u + 0x9e3779b9u * (frames_ + 1), &depth, &labels);
        !s.ok()) {
      return s;
    }
  }
  std::vector<int> seen_px(index.size(), 0);
  for (int v = 0; v < labels.rows; ++v) {
    const int32_t* row = labels.ptr<int32_t>(v);
    for (int u = 0; u < labels.cols; ++u) {
      if (row[u] >= 0) ++seen_px[row[u]];
    }
  }
  visible_in_last_frame_ = static_cast<int>(std::count_if(seen_px.begin(), seen_px.end(), [](int n) { return n > 0; }));
  absl::StatusOr<std::string> png = EncodeDepthPng16(depth, options_.depth_scale_m);
  if (!png.ok()) return png.status();
  if (!options_.record_dir.empty()) {
    if (absl::Status s = Record(frames_ + 1, *png, index, seen_px); !s.ok()) return s;
  }
  SensorFrame frame;
  frame.data = std::move(*png);
  frame.depth = true;
  frame.width_px = depth.cols;
  frame.height_px = depth.rows;
  frame.fx_px = scene_.camera.fx_px;
  frame.fy_px = scene_.camera.fy_px;
  frame.cx_px = scene_.camera.cx_px;
  frame.cy_px = scene_.camera.cy_px;
  frame.depth_scale_m = options_.depth_scale_m;
  frame.label = absl::StrCat("bin scan #", ++frames_, " (", in_bin(), " in bin, ", visible_in_last_frame_, " visible)");
  return std::optional<SensorFrame>(std::move(frame));
}

absl::Status SyntheticBinSource::Record(int scan, const std::string& png, const std::vector<int>& index,
                                       const std::vector<int>& seen_px) const {
  const auto pose = [](const Eigen::Isometry3d& X) {
    const Eigen::Quaterniond q(X.linear());
    return nlohmann::json{{"position_m", {X.translation().x(), X.translation().y(), X.translation().z()}},
                          {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
  };
  const std::string base = absl::StrFormat("%s/scan_%03d", options_.record_dir, scan);
  const auto write = [](const std::string& path, const std::string& bytes) -> absl::Status {
    std::ofstream out(path, std::ios::binary);
    out << bytes;
    out.close();
    if (!out) return absl::UnavailableError("synthetic bin: cannot write " + path + " (record_dir)");
    return absl::OkStatus();
  };
  if (absl::Status s = write(base + ".png", png); !s.ok()) return s;
  const nlohmann::json intrinsics = {{"width_px", scene_.camera.width_px}, {"height_px", scene_.camera.height_px},
                                     {"fx_px", scene_.camera.fx_px},       {"fy_px", scene_.camera.fy_px},
                                     {"cx_px", scene_.camera.cx_px},       {"cy_px", scene_.camera.cy_px},
                                     {"depth_scale_m", options_.depth_scale_m}, {"X_WS", pose(scene_.X_WS)}};
  if (absl::Status s = write(base + ".json", intrinsics.dump(2) + "\n"); !s.ok()) return s;
  nlohmann::json parts = nlohmann::json::array();
  for (size_t k = 0; k < index.size(); ++k) {
    parts.push_back({{"instance", index[k]}, {"X_WO", pose(scene_.instances[index[k]].X_WO)},
                     {"visible_px", seen_px[k]}});
  }
  return write(base + ".truth.json",
               nlohmann::json{{"scan", scan}, {"shakes", shakes_}, {"in_bin", parts}}.dump(2) + "\n");
}

std::string SyntheticBinSource::Describe() const {
  const Eigen::Isometry3d& X = options_.X_ES ? *options_.X_ES : scene_.X_WS;
  const Eigen::Vector3d p = X.translation();
  const Eigen::Quaterniond q(X.linear());
  return absl::StrFormat(
      "synthetic bin: %d of %d parts dropped (%s, seed %u) into a %.0f x %.0f x %.0f mm bin; depth %d x %d, "
      "sensor %s position_m [%.4f, %.4f, %.4f] quaternion_wxyz [%.6f, %.6f, %.6f, %.6f] (%s); %s; %s",
      dropped(), options_.parts, options_.mesh_path, options_.seed, 1e3 * options_.bin_inner_size_m.x(),
      1e3 * options_.bin_inner_size_m.y(), 1e3 * options_.bin_inner_size_m.z(), scene_.camera.width_px,
      scene_.camera.height_px, options_.X_ES ? "on the flange, X_ES" : "X_WS", p.x(), p.y(), p.z(), q.w(), q.x(),
      q.y(), q.z(),
      options_.X_ES ? "the true pose; the cell's eye-in-hand HAND_EYE calibration estimates it"
                    : "the cell's SENSOR_TO_WORLD calibration must be this pose",
      GraspRuleText(options_),
      options_.resettle ? "the pile resettles under gravity" : "no resettling (resettle: false): parts left float");
}

bool SyntheticBinSource::TryPhysicalGrasp(const Eigen::Isometry3d& X_WT, BinGraspEvent* event) {
  std::vector<Eigen::Isometry3d> X_WO;
  std::vector<bool> present;
  for (size_t i = 0; i < removed_.size(); ++i) {
    X_WO.push_back(scene_.instances[i].X_WO);
    present.push_back(!removed_[i]);
  }
  absl::StatusOr<SimulatedGraspResult> r = SimulateGrasp(mesh_O_, X_WO, present, X_WT, *options_.gripper);
  if (!r.ok()) {
    event->outcome = GraspOutcome::kOffPart;
    event->detail = absl::StrCat("the simulation failed: ", r.status().message());
    return false;
  }
  event->outcome = r->outcome;
  event->intended_instance = r->intended;
  event->nearest_instance = r->intended >= 0 ? r->intended : event->nearest_instance;
  event->detail = r->detail;
  return r->outcome == GraspOutcome::kHeld;
}

bool SyntheticBinSource::TryGrasp(const Eigen::Isometry3d& X_WT) {
  BinGraspEvent event;
  event.p_WT = X_WT.translation();
  event.distance_m = std::numeric_limits<double>::infinity();
  const Eigen::AlignedBox3d box_O = mesh_O_.Bounds();
  for (size_t i = 0; i < removed_.size(); ++i) {
    if (removed_[i]) continue;
    const Eigen::Vector3d p_O = scene_.instances[i].X_WO.inverse() * event.p_WT;
    double d;
    if (box_O.exteriorDistance(p_O) > event.distance_m) continue;  // cannot beat the best so far
    if (box_O.contains(p_O) && part_O_->IsInside(p_O.cast<float>(), 0)) {
      d = 0.0;
    } else {
      d = PointMeshSurfaceDistance(mesh_O_, p_O);
    }
    if (d < event.distance_m) {
      event.distance_m = d;
      event.nearest_instance = static_cast<int>(i);
    }
  }
  if (options_.gripper) {
    event.taken = TryPhysicalGrasp(X_WT, &event);
  } else {
    event.taken = event.nearest_instance >= 0 && event.distance_m <= options_.grasp_tolerance_m;
  }
  if (event.taken) {
    removed_[event.nearest_instance] = true;
    ++held_;
    if (options_.resettle) settle_error_ = SettleRemaining();  // what lay on the part taken out comes down
  }
  if (event.nearest_instance < 0) event.distance_m = 0;
  grasps_.push_back(event);
  return event.taken;
}

absl::Status SyntheticBinSource::SettleRemaining() {
  std::vector<Eigen::Isometry3d> X_WO;
  std::vector<size_t> index;
  for (size_t i = 0; i < removed_.size(); ++i) {
    if (removed_[i]) continue;
    X_WO.push_back(scene_.instances[i].X_WO);
    index.push_back(i);
  }
  absl::StatusOr<SettleResult> settled = SettleInstances(mesh_O_, params_, &X_WO);
  if (!settled.ok()) {
    return absl::InternalError(absl::StrCat("synthetic bin: settling failed: ", settled.status().message()));
  }
  settled_moves_ += settled->moved;
  const Eigen::Isometry3d X_SW = scene_.X_WS.inverse();
  for (size_t k = 0; k < index.size(); ++k) {
    scene_.instances[index[k]].X_WO = X_WO[k];
    scene_.instances[index[k]].X_SO = X_SW * X_WO[k];
  }
  return absl::OkStatus();
}

absl::Status SyntheticBinSource::Shake() {
  const int count = in_bin();
  SyntheticBinParams params = params_;
  params.num_instances = count;
  // A fresh seed per shake; should the drop not place them all (a full bin), the next seeds are tried.
  for (uint32_t retry = 0; retry < 4; ++retry) {
    params.seed = options_.seed * 2654435761u + 0x9e3779b9u * static_cast<uint32_t>(shakes_ + 1) + 7919u * retry;
    absl::StatusOr<std::vector<Eigen::Isometry3d>> X_WO = DropInstances(mesh_O_, params);
    if (!X_WO.ok()) return X_WO.status();
    if (static_cast<int>(X_WO->size()) < count) continue;
    const Eigen::Isometry3d X_SW = scene_.X_WS.inverse();
    scene_.instances.clear();
    for (const Eigen::Isometry3d& X : *X_WO) {
      SyntheticInstance instance;
      instance.X_WO = X;
      instance.X_SO = X_SW * X;
      scene_.instances.push_back(instance);
    }
    removed_.assign(scene_.instances.size(), false);
    drop_render_is_current_ = false;  // scene_.depth_m is the first drop's render
    if (options_.resettle) {
      if (absl::Status s = SettleRemaining(); !s.ok()) return s;
    }
    ++shakes_;
    last_shake_ = absl::StrFormat("bin shaken: %d parts dropped again (seed %u)", count, params.seed);
    return absl::OkStatus();
  }
  return absl::InternalError(absl::StrCat("synthetic bin: the shake could not drop all ", count, " parts again"));
}

void SyntheticBinSource::Release(const Eigen::Isometry3d& /*X_WT*/) {
  if (held_ > 0) {
    --held_;
    ++delivered_;
  }
}

}  // namespace binpick::cell
