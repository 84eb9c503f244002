#include "server/resource_validation.h"

#include <cmath>
#include <set>

#include <Eigen/LU>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "engine/geometry/rigid_transform.h"
#include "server/auth.h"
#include "server/proto_convert.h"

namespace binpick::server {
namespace {

using binpick::v1::Pose;

absl::Status CheckPose(const Pose& pose, const std::string& what) {
  std::vector<double> p(pose.position_m().begin(), pose.position_m().end());
  std::vector<double> q(pose.quaternion_wxyz().begin(), pose.quaternion_wxyz().end());
  return RigidTransformFromPositionQuaternion(p, q, what.c_str()).status();
}

absl::Status CheckFinite(double v, const std::string& what) {
  if (!std::isfinite(v)) return absl::InvalidArgumentError(absl::StrCat(what, " is NaN or Inf"));
  return absl::OkStatus();
}

template <typename Repeated>
absl::Status CheckVector(const Repeated& values, int count, bool positive, const std::string& what) {
  if (values.size() != count) {
    return absl::InvalidArgumentError(absl::StrCat(what, " needs ", count, " values, got ", values.size()));
  }
  for (double v : values) {
    if (!std::isfinite(v)) return absl::InvalidArgumentError(absl::StrCat(what, " holds NaN or Inf"));
    if (positive && !(v > 0)) return absl::InvalidArgumentError(absl::StrCat(what, " values must be > 0"));
  }
  return absl::OkStatus();
}

absl::Status CheckAxis(const google::protobuf::RepeatedField<double>& axis, const std::string& what) {
  if (axis.empty()) return absl::OkStatus();
  if (absl::Status s = CheckVector(axis, 3, false, what); !s.ok()) return s;
  if (Eigen::Vector3d(axis[0], axis[1], axis[2]).norm() < 1e-9) {
    return absl::InvalidArgumentError(absl::StrCat(what, " must not be the zero vector"));
  }
  return absl::OkStatus();
}

absl::Status CheckSymmetry(const binpick::v1::Symmetry& s, const std::string& what) {
  if (absl::Status a = CheckAxis(s.axis(), what + ".axis"); !a.ok()) return a;
  switch (s.kind()) {
    case binpick::v1::SYMMETRY_KIND_UNSPECIFIED:
    case binpick::v1::SYMMETRY_KIND_NONE:
      return absl::OkStatus();
    case binpick::v1::SYMMETRY_KIND_DISCRETE:
      if (s.order() < 2 || s.order() > 360) {
        return absl::InvalidArgumentError(absl::StrCat(what, ".order must be 2..360 for a discrete symmetry, got ",
                                                       s.order()));
      }
      return absl::OkStatus();
    case binpick::v1::SYMMETRY_KIND_CONTINUOUS:
      if (s.step_deg() != 0 && !(s.step_deg() > 0 && s.step_deg() <= 180)) {
        return absl::InvalidArgumentError(absl::StrCat(what, ".step_deg must be in (0, 180], got ", s.step_deg()));
      }
      return absl::OkStatus();
    default:
      return absl::InvalidArgumentError(absl::StrCat(what, ".kind ", s.kind(), " is not a known symmetry kind"));
  }
}

absl::Status CheckRefName(const std::string& name, const std::string& collection, const std::string& what) {
  if (name.empty()) return absl::OkStatus();
  absl::StatusOr<std::string> id = IdOf(name, collection);
  if (!id.ok()) return absl::InvalidArgumentError(absl::StrCat(what, ": ", id.status().message()));
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateId(const std::string& id, const char* what) {
  bool ok = !id.empty() && id.size() <= 63 && (std::islower(id[0]) || std::isdigit(id[0]));
  for (char c : id) ok = ok && (std::islower(c) || std::isdigit(c) || c == '-' || c == '_' || c == '.');
  if (!ok) {
    return absl::InvalidArgumentError(absl::StrCat(what, " '", id,
                                                   "' is not a valid id: use 1-63 of [a-z0-9._-], starting with a "
                                                   "letter or digit"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> IdOf(const std::string& name, const std::string& collection) {
  std::vector<std::string> parts = absl::StrSplit(name, '/');
  if (collection == "calibrations") {
    if (parts.size() == 4 && parts[0] == "cells" && parts[2] == "calibrations" &&
        ValidateId(parts[1], "cell").ok() && ValidateId(parts[3], "calibration").ok()) {
      return parts[3];
    }
    return absl::InvalidArgumentError(
        absl::StrCat("'", name, "' is not a calibration name; expected cells/{cell}/calibrations/{calibration}"));
  }
  if (parts.size() == 2 && parts[0] == collection && ValidateId(parts[1], "id").ok()) return parts[1];
  return absl::InvalidArgumentError(
      absl::StrCat("'", name, "' is not a ", collection, " name; expected ", collection, "/{id}"));
}

absl::StatusOr<std::string> CellOfCalibration(const std::string& name) {
  if (absl::StatusOr<std::string> id = IdOf(name, "calibrations"); !id.ok()) return id.status();
  std::vector<std::string> parts = absl::StrSplit(name, '/');
  return absl::StrCat("cells/", parts[1]);
}

absl::StatusOr<TriangleMesh> ImportApiMesh(const binpick::v1::Mesh& mesh, const char* field,
                                           const MeshImportLimits& limits, const StopCheck& stop) {
  static const std::pair<binpick::v1::MeshFormat, MeshFileFormat> kFormats[] = {
      {binpick::v1::MESH_FORMAT_STL, MeshFileFormat::kStl}, {binpick::v1::MESH_FORMAT_OBJ, MeshFileFormat::kObj},
      {binpick::v1::MESH_FORMAT_PLY, MeshFileFormat::kPly}, {binpick::v1::MESH_FORMAT_OFF, MeshFileFormat::kOff},
      {binpick::v1::MESH_FORMAT_GLTF, MeshFileFormat::kGltf}, {binpick::v1::MESH_FORMAT_GLB, MeshFileFormat::kGlb}};
  const MeshFileFormat* format = nullptr;
  for (const auto& [api, engine] : kFormats) {
    if (api == mesh.format()) format = &engine;
  }
  if (format == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".format must be set (STL, OBJ, PLY, OFF, GLTF, GLB)"));
  }
  const double metres_per_unit = MetresPerUnit(mesh.unit());
  if (metres_per_unit == 0.0) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".unit must be set (METRE, MILLIMETRE, CENTIMETRE, INCH)"));
  }
  absl::StatusOr<TriangleMesh> imported = ImportMesh(mesh.data(), *format, metres_per_unit, limits, stop);
  if (!imported.ok() && (absl::IsDeadlineExceeded(imported.status()) || absl::IsCancelled(imported.status()))) {
    return imported.status();
  }
  if (!imported.ok()) {
    return absl::Status(imported.status().code(), absl::StrCat(field, ": ", imported.status().message()));
  }
  return imported;
}

absl::Status ImportMeshField(binpick::v1::Mesh* mesh, const char* field, bool required,
                             const MeshImportLimits& limits, std::vector<store::MeshBlob>* blobs,
                             const StopCheck& stop) {
  if (mesh->data().empty()) {
    if (!mesh->info().sha256().empty()) return absl::OkStatus();  // unchanged stored mesh
    if (required) {
      return absl::InvalidArgumentError(absl::StrCat(field, ".data is empty: upload the mesh file's bytes"));
    }
    mesh->Clear();
    return absl::OkStatus();
  }
  absl::StatusOr<TriangleMesh> imported = ImportApiMesh(*mesh, field, limits, stop);
  if (!imported.ok()) return imported.status();
  if (absl::Status s = CheckStop(stop); !s.ok()) return s;
  binpick::v1::MeshInfo* info = mesh->mutable_info();
  info->Clear();
  info->set_vertex_count(static_cast<int64_t>(imported->vertices.size()));
  info->set_triangle_count(static_cast<int64_t>(imported->triangles.size()));
  const Eigen::AlignedBox3d box = imported->Bounds();
  for (int i = 0; i < 3; ++i) {
    info->add_bounds_min_m(box.min()[i]);
    info->add_bounds_max_m(box.max()[i]);
  }
  info->set_diameter_m(imported->BoundsDiagonal());
  info->set_surface_area_m2(imported->SurfaceArea());
  info->set_sha256(Sha256Hex(mesh->data()));
  info->set_size_bytes(static_cast<int64_t>(mesh->data().size()));
  blobs->push_back({info->sha256(), mesh->data()});
  return absl::OkStatus();
}

absl::Status ValidatePart(const binpick::v1::Part& part) {
  if (absl::Status s = CheckSymmetry(part.symmetry(), "part.symmetry"); !s.ok()) return s;
  std::set<std::string> names;
  for (int i = 0; i < part.grasp_points_size(); ++i) {
    const binpick::v1::GraspPoint& g = part.grasp_points(i);
    const std::string what = absl::StrCat("part.grasp_points[", i, "]");
    bool name_ok = !g.name().empty() && g.name().size() <= 63;
    for (char c : g.name()) name_ok = name_ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.');
    if (!name_ok) {
      return absl::InvalidArgumentError(absl::StrCat(what, ".name '", g.name(), "' must be 1-63 of [A-Za-z0-9_.-]"));
    }
    if (!names.insert(g.name()).second) {
      return absl::InvalidArgumentError(absl::StrCat(what, ".name '", g.name(), "' is used twice in this part"));
    }
    if (absl::Status s = CheckPose(g.x_og(), what + ".X_OG"); !s.ok()) return s;
    if (absl::Status s = CheckAxis(g.approach_axis(), what + ".approach_axis"); !s.ok()) return s;
    if (absl::Status s = CheckSymmetry(g.symmetry(), what + ".symmetry"); !s.ok()) return s;
  }
  const binpick::v1::Template2D& t = part.template_2d();
  if (!t.mask_png().empty() && !(t.mask_mm_per_px() > 0 && std::isfinite(t.mask_mm_per_px()))) {
    return absl::InvalidArgumentError("part.template_2d.mask_mm_per_px must be > 0 when mask_png is set");
  }
  if (!t.origin_px().empty()) {
    if (absl::Status s = CheckVector(t.origin_px(), 2, false, "part.template_2d.origin_px"); !s.ok()) return s;
  }
  const binpick::v1::PartTeachRecord& teach = part.teach();
  if (teach.merged_points_xyz_f32().size() % 12 != 0 ||
      teach.merged_normals_xyz_f32().size() != teach.merged_points_xyz_f32().size()) {
    return absl::InvalidArgumentError(
        "part.teach.merged_points_xyz_f32 must hold 12 bytes a point, and merged_normals_xyz_f32 as many bytes");
  }
  return absl::OkStatus();
}

absl::Status ValidateGripper(const binpick::v1::Gripper& gripper) {
  if (gripper.kind() != binpick::v1::GRIPPER_KIND_PARALLEL && gripper.kind() != binpick::v1::GRIPPER_KIND_VACUUM) {
    return absl::InvalidArgumentError("gripper.kind must be PARALLEL or VACUUM");
  }
  if (absl::Status s = CheckPose(gripper.x_tm(), "gripper.X_TM"); !s.ok()) return s;
  if (absl::Status s = CheckPose(gripper.x_gt(), "gripper.X_GT"); !s.ok()) return s;
  if (!std::isfinite(gripper.max_opening_m()) || gripper.max_opening_m() < 0) {
    return absl::InvalidArgumentError("gripper.max_opening_m must be a finite number >= 0");
  }
  if (!std::isfinite(gripper.cup_diameter_m()) || gripper.cup_diameter_m() < 0) {
    return absl::InvalidArgumentError("gripper.cup_diameter_m must be a finite number >= 0");
  }
  if (gripper.cup_diameter_m() > 0 && gripper.kind() != binpick::v1::GRIPPER_KIND_VACUUM) {
    return absl::InvalidArgumentError("gripper.cup_diameter_m is for VACUUM grippers (the suction cup's lip)");
  }
  for (int i = 0; i < gripper.contact_zones_size(); ++i) {
    const std::string what = absl::StrCat("gripper.contact_zones[", i, "]");
    const binpick::v1::ContactZone& z = gripper.contact_zones(i);
    if (absl::Status s = CheckVector(z.min_m(), 3, false, what + ".min_m"); !s.ok()) return s;
    if (absl::Status s = CheckVector(z.max_m(), 3, false, what + ".max_m"); !s.ok()) return s;
    for (int k = 0; k < 3; ++k) {
      if (!(z.min_m(k) < z.max_m(k))) return absl::InvalidArgumentError(what + ": min_m must be below max_m");
    }
  }
  return absl::OkStatus();
}

absl::Status ValidateCell(const binpick::v1::Cell& cell) {
  if (absl::Status s = CheckPose(cell.x_ws(), "cell.X_WS"); !s.ok()) return s;
  if (cell.has_bin()) {
    if (absl::Status s = CheckPose(cell.bin().x_wb(), "cell.bin.X_WB"); !s.ok()) return s;
    if (absl::Status s = CheckVector(cell.bin().inner_size_m(), 3, true, "cell.bin.inner_size_m"); !s.ok()) return s;
    if (!std::isfinite(cell.bin().wall_thickness_m()) || cell.bin().wall_thickness_m() < 0) {
      return absl::InvalidArgumentError("cell.bin.wall_thickness_m must be a finite number >= 0");
    }
  }
  const binpick::v1::ImageRect& r = cell.roi().image_rect();
  if (r.x_px() < 0 || r.y_px() < 0 || r.width_px() < 0 || r.height_px() < 0) {
    return absl::InvalidArgumentError("cell.roi.image_rect values must be >= 0");
  }
  if (cell.roi().has_world_box()) {
    if (absl::Status s = CheckPose(cell.roi().world_box().x_wr(), "cell.roi.world_box.X_WR"); !s.ok()) return s;
    if (absl::Status s = CheckVector(cell.roi().world_box().size_m(), 3, true, "cell.roi.world_box.size_m"); !s.ok()) {
      return s;
    }
  }
  if (absl::Status s = CheckRefName(cell.default_part(), "parts", "cell.default_part"); !s.ok()) return s;
  if (absl::Status s = CheckRefName(cell.default_gripper(), "grippers", "cell.default_gripper"); !s.ok()) return s;
  if (!std::isfinite(cell.max_tilt_deg()) || cell.max_tilt_deg() < 0 || cell.max_tilt_deg() > 90) {
    return absl::InvalidArgumentError("cell.max_tilt_deg must be in [0, 90]");
  }
  return absl::OkStatus();
}

absl::Status ValidateCalibration(const binpick::v1::Calibration& c) {
  using binpick::v1::Calibration;
  switch (c.kind()) {
    case binpick::v1::CALIBRATION_KIND_SENSOR_TO_WORLD:
    case binpick::v1::CALIBRATION_KIND_HAND_EYE:
      if (!c.has_x_ws() && !c.has_x_es()) {
        return absl::InvalidArgumentError("calibration of this kind needs X_WS (or X_ES for eye-in-hand)");
      }
      break;
    case binpick::v1::CALIBRATION_KIND_HOMOGRAPHY: {
      if (absl::Status s = CheckVector(c.h_wi(), 9, false, "calibration.h_wi"); !s.ok()) return s;
      Eigen::Matrix3d H;
      for (int i = 0; i < 9; ++i) H(i / 3, i % 3) = c.h_wi(i);
      if (std::abs(H.determinant()) < 1e-12 * std::pow(H.norm(), 3)) {
        return absl::InvalidArgumentError("calibration.h_wi is singular: it does not map the image onto a plane");
      }
      break;
    }
    case binpick::v1::CALIBRATION_KIND_PER_AREA:
      if (c.areas().empty()) return absl::InvalidArgumentError("calibration of kind PER_AREA needs areas");
      if (c.areas_x() != 0 || c.areas_y() != 0) {  // a solved grid (binpick calibrate areas) must be consistent
        if (c.areas_x() < 1 || c.areas_y() < 1 || c.areas_size() != c.areas_x() * c.areas_y()) {
          return absl::InvalidArgumentError("calibration.areas must hold areas_x * areas_y areas (row-major)");
        }
        if (absl::Status s = CheckVector(c.grid_min_m(), 2, false, "calibration.grid_min_m"); !s.ok()) return s;
        if (absl::Status s = CheckVector(c.grid_max_m(), 2, false, "calibration.grid_max_m"); !s.ok()) return s;
        if (!(c.blend_fraction() >= 0.0 && c.blend_fraction() <= 1.0)) {
          return absl::InvalidArgumentError("calibration.blend_fraction must be in (0, 1] (0 = 1)");
        }
      }
      break;
    default:
      return absl::InvalidArgumentError(
          "calibration.kind must be SENSOR_TO_WORLD, PER_AREA, HOMOGRAPHY or HAND_EYE");
  }
  if (absl::Status s = CheckPose(c.x_ws(), "calibration.X_WS"); !s.ok()) return s;
  if (absl::Status s = CheckPose(c.x_es(), "calibration.X_ES"); !s.ok()) return s;
  if (absl::Status s = CheckPose(c.x_sp(), "calibration.X_SP"); !s.ok()) return s;
  if (absl::Status s = CheckPose(c.hand_eye().x_wp(), "calibration.hand_eye.X_WP"); !s.ok()) return s;
  if (absl::Status s = CheckPose(c.hand_eye().x_ep(), "calibration.hand_eye.X_EP"); !s.ok()) return s;
  for (int i = 0; i < c.areas_size(); ++i) {
    const std::string what = absl::StrCat("calibration.areas[", i, "]");
    if (absl::Status s = CheckVector(c.areas(i).min_m(), 2, false, what + ".min_m"); !s.ok()) return s;
    if (absl::Status s = CheckVector(c.areas(i).max_m(), 2, false, what + ".max_m"); !s.ok()) return s;
    if (absl::Status s = CheckPose(c.areas(i).x_ws(), what + ".X_WS"); !s.ok()) return s;
  }
  for (double r : c.residuals_mm()) {
    if (absl::Status s = CheckFinite(r, "calibration.residuals_mm"); !s.ok()) return s;
  }
  if (absl::Status s = CheckFinite(c.rms_mm(), "calibration.rms_mm"); !s.ok()) return s;
  return CheckFinite(c.plane_z_m(), "calibration.plane_z_m");
}

}  // namespace binpick::server
