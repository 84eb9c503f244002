#include "server/resource_repository.h"

#include <cstring>

#include <google/protobuf/util/field_mask_util.h>
#include <google/protobuf/util/time_util.h>
#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "server/resource_validation.h"

namespace binpick::server {
namespace {

namespace v1 = binpick::v1;
using google::protobuf::FieldMask;
using google::protobuf::util::FieldMaskUtil;
using google::protobuf::util::TimeUtil;

// What differs between the resource kinds.
template <typename Msg>
struct Kind;

template <>
struct Kind<v1::Part> {
  static constexpr const char* kCollection = "parts";
  static std::vector<std::pair<v1::Mesh*, const char*>> Meshes(v1::Part& p) { return {{p.mutable_mesh(), "part.mesh"}}; }
  static constexpr bool kFirstMeshRequired = true;
  static absl::Status Validate(const v1::Part& p) { return ValidatePart(p); }
  static std::vector<std::string> Refs(const v1::Part&) { return {}; }
  static void StripBytes(v1::Part& p) {
    p.mutable_mesh()->clear_data();
    p.mutable_template_2d()->clear_mask_png();
    if (p.has_teach()) {
      p.mutable_teach()->clear_merged_points_xyz_f32();
      p.mutable_teach()->clear_merged_normals_xyz_f32();
    }
  }
};

template <>
struct Kind<v1::Gripper> {
  static constexpr const char* kCollection = "grippers";
  static std::vector<std::pair<v1::Mesh*, const char*>> Meshes(v1::Gripper& g) {
    return {{g.mutable_mesh(), "gripper.mesh"}, {g.mutable_collision_mesh(), "gripper.collision_mesh"}};
  }
  static constexpr bool kFirstMeshRequired = true;
  static absl::Status Validate(const v1::Gripper& g) { return ValidateGripper(g); }
  static std::vector<std::string> Refs(const v1::Gripper&) { return {}; }
  static void StripBytes(v1::Gripper& g) {
    g.mutable_mesh()->clear_data();
    g.mutable_collision_mesh()->clear_data();
  }
};

template <>
struct Kind<v1::Cell> {
  static constexpr const char* kCollection = "cells";
  static std::vector<std::pair<v1::Mesh*, const char*>> Meshes(v1::Cell&) { return {}; }
  static constexpr bool kFirstMeshRequired = false;
  static absl::Status Validate(const v1::Cell& c) { return ValidateCell(c); }
  static std::vector<std::string> Refs(const v1::Cell& c) {
    std::vector<std::string> refs;
    if (!c.default_part().empty()) refs.push_back(c.default_part());
    if (!c.default_gripper().empty()) refs.push_back(c.default_gripper());
    return refs;
  }
  static void StripBytes(v1::Cell&) {}
};

template <>
struct Kind<v1::Calibration> {
  static constexpr const char* kCollection = "calibrations";
  static std::vector<std::pair<v1::Mesh*, const char*>> Meshes(v1::Calibration&) { return {}; }
  static constexpr bool kFirstMeshRequired = false;
  static absl::Status Validate(const v1::Calibration& c) { return ValidateCalibration(c); }
  static std::vector<std::string> Refs(const v1::Calibration&) { return {}; }
  static void StripBytes(v1::Calibration&) {}
};

// Fields the server owns; a client may not write them.
const char* const kOutputOnly[] = {"name", "revision", "create_time", "update_time", "token"};

bool IsOutputOnly(const std::string& path) {
  for (const char* field : kOutputOnly) {
    if (path == field) return true;
  }
  return path.size() >= 5 && path.compare(path.size() - 5, 5, ".info") == 0;
}

// The mask an empty update_mask stands for: every top-level field set in `patch`, less output-only ones.
FieldMask MaskOfSetFields(const google::protobuf::Message& patch) {
  FieldMask mask;
  std::vector<const google::protobuf::FieldDescriptor*> fields;
  patch.GetReflection()->ListFields(patch, &fields);
  for (const auto* field : fields) {
    if (!IsOutputOnly(field->name())) mask.add_paths(field->name());
  }
  return mask;
}

// Makes mask-applied meshes re-import only when the patch brought new bytes.
template <typename Msg>
void SetMeta(Msg& msg, const store::StoredResource& stored) {
  msg.set_name(stored.name);
  msg.set_revision(stored.revision);
  *msg.mutable_create_time() = TimeUtil::MicrosecondsToTimestamp(stored.create_time_us);
  *msg.mutable_update_time() = TimeUtil::MicrosecondsToTimestamp(stored.update_time_us);
}

}  // namespace

template <typename Msg>
absl::StatusOr<Msg> ResourceRepository::Decode(const store::StoredResource& stored, bool full) const {
  Msg msg;
  if (!msg.ParseFromString(stored.body)) {
    return absl::DataLossError(absl::StrCat(stored.name, " revision ", stored.revision, " is corrupt in the database"));
  }
  SetMeta(msg, stored);
  if (full) {
    for (auto& [mesh, field] : Kind<Msg>::Meshes(msg)) {
      // A named reference, not the structured binding: a lambda may not capture a binding before C++20.
      const std::string& sha256 = mesh->info().sha256();
      if (sha256.empty()) continue;
      absl::StatusOr<std::string> data =
          TimedDatabaseCall(metrics_, "get_mesh", [&] { return store_->GetMesh(sha256); });
      if (!data.ok()) return data.status();
      mesh->set_data(std::move(*data));
    }
  } else {
    Kind<Msg>::StripBytes(msg);
  }
  return msg;
}

template <typename Msg>
absl::StatusOr<Msg> ResourceRepository::Get(const std::string& name, int64_t revision, bool full) const {
  if (absl::StatusOr<std::string> id = IdOf(name, Kind<Msg>::kCollection); !id.ok()) return id.status();
  if (revision < 0) return absl::InvalidArgumentError("revision must be >= 0 (0 = current)");
  absl::StatusOr<store::StoredResource> stored =
      TimedDatabaseCall(metrics_, "get", [&] { return store_->Get(name, revision); });
  if (!stored.ok()) return stored.status();
  return Decode<Msg>(*stored, full);
}

template <typename Msg>
absl::StatusOr<Page<Msg>> ResourceRepository::List(const std::string& parent, int page_size,
                                                   const std::string& page_token, bool full) const {
  if (page_size < 0 || page_size > 1000) {
    return absl::InvalidArgumentError(absl::StrCat("page_size must be 0..1000 (0 = 50), got ", page_size));
  }
  absl::StatusOr<store::ListPage> page =
      TimedDatabaseCall(metrics_, "list", [&] {
        return store_->List(Kind<Msg>::kCollection, parent, page_size == 0 ? 50 : page_size, page_token);
      });
  if (!page.ok()) return page.status();
  Page<Msg> out;
  out.next_page_token = page->next_page_token;
  for (const store::StoredResource& stored : page->resources) {
    absl::StatusOr<Msg> msg = Decode<Msg>(stored, full);
    if (!msg.ok()) return msg.status();
    out.items.push_back(std::move(*msg));
  }
  return out;
}

absl::StatusOr<std::vector<store::ResourceWrite>> ResourceRepository::Deactivations(
    const v1::Calibration& c) const {
  std::vector<store::ResourceWrite> writes;
  if (!c.active()) return writes;
  absl::StatusOr<std::string> cell = CellOfCalibration(c.name());
  if (!cell.ok()) return cell.status();
  std::string token;
  do {
    absl::StatusOr<store::ListPage> page = TimedDatabaseCall(
        metrics_, "list", [&] { return store_->List("calibrations", *cell, 1000, token); });
    if (!page.ok()) return page.status();
    for (const store::StoredResource& stored : page->resources) {
      v1::Calibration other;
      if (stored.name == c.name() || !other.ParseFromString(stored.body)) continue;
      if (!other.active() || other.kind() != c.kind()) continue;
      other.set_active(false);
      store::ResourceWrite w;
      w.resource = stored;
      w.resource.body = other.SerializeAsString();
      w.expected_revision = stored.revision;
      writes.push_back(std::move(w));
    }
    token = page->next_page_token;
  } while (!token.empty());
  return writes;
}

template <typename Msg>
absl::StatusOr<Msg> ResourceRepository::Store(Msg msg, store::ResourceWrite write,
                                               std::vector<store::ResourceWrite> extra, const StopCheck& stop) const {
  if (absl::Status s = Kind<Msg>::Validate(msg); !s.ok()) return s;
  bool first = true;
  for (auto& [mesh, field] : Kind<Msg>::Meshes(msg)) {
    const bool required = first && Kind<Msg>::kFirstMeshRequired;
    first = false;
    if (!mesh->data().empty()) {  // a line before the long part, so an operator (and a test) sees it under way
      spdlog::info("mesh import: {} {} of {} bytes", msg.name(), field, mesh->data().size());
    }
    if (absl::Status s = ImportMeshField(mesh, field, required, mesh_limits_, &write.meshes, stop); !s.ok()) {
      return s;
    }
    mesh->clear_data();
    if (mesh->ByteSizeLong() == 0) {  // an optional mesh left out stays unset, not an empty message
      msg.GetReflection()->ClearField(&msg, msg.GetDescriptor()->FindFieldByName(std::strchr(field, '.') + 1));
    }
  }
  for (const std::string& ref : Kind<Msg>::Refs(msg)) write.refs.push_back(ref);
  // The body holds no server-owned fields: they live in the store's columns.
  for (const char* field : kOutputOnly) {
    const auto* descriptor = msg.GetDescriptor()->FindFieldByName(field);
    if (descriptor != nullptr) msg.GetReflection()->ClearField(&msg, descriptor);
  }
  write.resource.body = msg.SerializeAsString();
  const bool durable = std::is_same_v<Msg, v1::Calibration>;
  // The last moment to give up: once the write starts, it commits whole (the store's transaction).
  if (absl::Status s = CheckStop(stop); !s.ok()) return s;
  std::vector<store::ResourceWrite> writes;
  writes.push_back(std::move(write));
  for (auto& w : extra) writes.push_back(std::move(w));
  absl::StatusOr<std::vector<store::StoredResource>> stored = TimedDatabaseCall(
      metrics_, "write", [&] { return store_->Write(std::move(writes), durable); });
  if (!stored.ok()) return stored.status();
  SetMeta(msg, stored->front());
  return msg;
}

template <typename Msg>
absl::StatusOr<Msg> ResourceRepository::Create(Msg msg, const std::string& name, const std::string& parent,
                                               const std::string& token_sha256, const StopCheck& stop) const {
  msg.set_name(name);
  store::ResourceWrite write;
  write.resource.name = name;
  write.resource.collection = Kind<Msg>::kCollection;
  write.resource.parent = parent;
  if (!token_sha256.empty()) write.token_sha256 = token_sha256;
  std::vector<store::ResourceWrite> extra;
  if constexpr (std::is_same_v<Msg, v1::Calibration>) {
    absl::StatusOr<std::vector<store::ResourceWrite>> off = Deactivations(msg);
    if (!off.ok()) return off.status();
    extra = std::move(*off);
  }
  return Store(std::move(msg), std::move(write), std::move(extra), stop);
}

template <typename Msg>
absl::StatusOr<Msg> ResourceRepository::Update(const Msg& patch, const FieldMask& mask,
                                               const StopCheck& stop) const {
  if (absl::StatusOr<std::string> id = IdOf(patch.name(), Kind<Msg>::kCollection); !id.ok()) return id.status();
  absl::StatusOr<store::StoredResource> stored =
      TimedDatabaseCall(metrics_, "get", [&] { return store_->Get(patch.name()); });
  if (!stored.ok()) return stored.status();
  if (patch.revision() != 0 && patch.revision() != stored->revision) {
    return absl::AbortedError(absl::StrCat(patch.name(), " is at revision ", stored->revision, ", not ",
                                           patch.revision(), ": read it again and retry"));
  }
  absl::StatusOr<Msg> current = Decode<Msg>(*stored, /*full=*/false);
  if (!current.ok()) return current.status();
  const FieldMask effective = mask.paths().empty() ? MaskOfSetFields(patch) : mask;
  for (const std::string& path : effective.paths()) {
    if (IsOutputOnly(path)) {
      return absl::InvalidArgumentError(absl::StrCat("update_mask names '", path, "', which the server sets"));
    }
    if (!FieldMaskUtil::GetFieldDescriptors(Msg::descriptor(), path, nullptr)) {
      return absl::InvalidArgumentError(absl::StrCat("update_mask names '", path, "', which is not a field of ",
                                                     Msg::descriptor()->name()));
    }
  }
  if (effective.paths().empty()) return *current;  // nothing to change: no new revision
  FieldMaskUtil::MergeOptions options;
  options.set_replace_message_fields(true);
  options.set_replace_repeated_fields(true);
  Msg merged = *current;
  FieldMaskUtil::MergeMessageTo(patch, effective, options, &merged);
  store::ResourceWrite write;
  write.resource = *stored;
  write.expected_revision = stored->revision;
  std::vector<store::ResourceWrite> extra;
  if constexpr (std::is_same_v<Msg, v1::Calibration>) {
    absl::StatusOr<std::vector<store::ResourceWrite>> off = Deactivations(merged);
    if (!off.ok()) return off.status();
    extra = std::move(*off);
  }
  return Store(std::move(merged), std::move(write), std::move(extra), stop);
}

#define BINPICK_INSTANTIATE(Msg)                                                                              \
  template absl::StatusOr<Msg> ResourceRepository::Get<Msg>(const std::string&, int64_t, bool) const;        \
  /* NOLINTNEXTLINE(bugprone-macro-parentheses): it reads "Page<Msg>>" as a shift; Msg is a type, never () */ \
  template absl::StatusOr<Page<Msg>> ResourceRepository::List<Msg>(const std::string&, int, const std::string&, \
                                                                    bool) const;                              \
  template absl::StatusOr<Msg> ResourceRepository::Create<Msg>(Msg, const std::string&, const std::string&,    \
                                                                const std::string&, const StopCheck&) const;  \
  template absl::StatusOr<Msg> ResourceRepository::Update<Msg>(const Msg&, const FieldMask&, const StopCheck&) const;
BINPICK_INSTANTIATE(v1::Part)
BINPICK_INSTANTIATE(v1::Gripper)
BINPICK_INSTANTIATE(v1::Cell)
BINPICK_INSTANTIATE(v1::Calibration)
#undef BINPICK_INSTANTIATE

}  // namespace binpick::server
