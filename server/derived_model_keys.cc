#include "server/derived_model_keys.h"

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"

namespace binpick::server {
namespace {

namespace v1 = binpick::v1;

// The message's bytes as hex: equal for equal field values (no maps, no unknown fields in these messages).
std::string Fingerprint(const google::protobuf::Message& message) {
  return absl::BytesToHexString(message.SerializeAsString());
}

}  // namespace

std::string MeshContentKey(const v1::Mesh& mesh) {
  if (mesh.info().sha256().empty()) return "";
  return absl::StrCat(mesh.info().sha256(), "/", mesh.format(), "/", mesh.unit());
}

std::string PartModelContentKey(const v1::Part& part) {
  const std::string mesh = MeshContentKey(part.mesh());
  return mesh.empty() ? "" : absl::StrCat(mesh, "/symmetry:", Fingerprint(part.symmetry()));
}

std::string PartTemplateContentKey(const v1::Part& part) {
  const v1::Template2D& t = part.template_2d();
  if (t.mask_mm_per_px() > 0) {
    v1::Template2D settings = t;
    settings.clear_mask_png();
    return absl::StrCat("mask of ", part.name(), "@", part.revision(), " created ", part.create_time().seconds(), ".",
                        part.create_time().nanos(), "/", Fingerprint(settings));
  }
  const std::string mesh = MeshContentKey(part.mesh());
  return mesh.empty() ? "" : absl::StrCat(mesh, "/two_sided:", t.two_sided());
}

std::string GripperModelContentKey(const v1::Gripper& gripper) {
  const bool has_collision = gripper.has_collision_mesh() && !gripper.collision_mesh().info().sha256().empty();
  const std::string mesh = MeshContentKey(has_collision ? gripper.collision_mesh() : gripper.mesh());
  if (mesh.empty()) return "";
  std::string key = absl::StrCat(mesh, "/X_TM:", Fingerprint(gripper.x_tm()));
  for (const v1::ContactZone& z : gripper.contact_zones()) absl::StrAppend(&key, "/zone:", Fingerprint(z));
  return key;
}

}  // namespace binpick::server
