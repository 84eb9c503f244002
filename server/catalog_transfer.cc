#include "server/catalog_transfer.h"

#include <google/protobuf/util/json_util.h>

#include "absl/strings/str_cat.h"

namespace binpick::server {
namespace {

namespace v1 = binpick::v1;

void ToProto(const store::StoredResource& r, v1::ExportedResource* out) {
  out->set_name(r.name);
  out->set_collection(r.collection);
  out->set_parent(r.parent);
  out->set_revision(r.revision);
  out->set_body(r.body);
  out->set_create_time_us(r.create_time_us);
  out->set_update_time_us(r.update_time_us);
}

absl::StatusOr<store::StoredResource> FromProto(const v1::ExportedResource& r) {
  if (r.name().empty() || r.collection().empty() || r.revision() < 1) {
    return absl::InvalidArgumentError(absl::StrCat("the catalog has a resource without name, collection or revision ",
                                                   ">= 1 ('", r.name(), "' revision ", r.revision(), ")"));
  }
  return store::StoredResource{r.name(), r.collection(), r.parent(), r.revision(),
                               r.body(), r.create_time_us(), r.update_time_us()};
}

v1::ExportedCatalog ToProto(const store::Catalog& c, int schema_version) {
  v1::ExportedCatalog out;
  out.set_schema_version(schema_version);
  for (const auto& r : c.resources) ToProto(r, out.add_resources());
  for (const auto& r : c.history) ToProto(r, out.add_history());
  for (const auto& m : c.meshes) {
    v1::ExportedMesh* mesh = out.add_meshes();
    mesh->set_sha256(m.sha256);
    mesh->set_data(m.data);
  }
  for (const auto& [from, to] : c.refs) {
    v1::ExportedReference* ref = out.add_references();
    ref->set_from(from);
    ref->set_to(to);
  }
  for (const auto& t : c.tokens) {
    v1::ExportedCellToken* token = out.add_cell_tokens();
    token->set_cell(t.cell);
    token->set_token_sha256(t.token_sha256);
    token->set_create_time_us(t.create_time_us);
  }
  for (const auto& o : c.outcomes) {
    v1::ExportedPickOutcome* outcome = out.add_pick_outcomes();
    outcome->set_cell(o.cell);
    outcome->set_part(o.part);
    outcome->set_grasp_point(o.grasp_point);
    outcome->set_success(o.success);
    outcome->set_reason(o.reason);
    outcome->set_x_m(o.x_m);
    outcome->set_y_m(o.y_m);
    outcome->set_z_m(o.z_m);
    outcome->set_time_us(o.time_us);
    outcome->set_not_attempted(!o.attempted);
    outcome->set_report_id(o.report_id);
  }
  for (const auto& v : c.drift_verdicts) {
    v1::ExportedDriftVerdict* verdict = out.add_drift_verdicts();
    verdict->set_cell(v.cell);
    verdict->set_calibration(v.calibration);
    verdict->set_calibration_revision(v.calibration_revision);
    verdict->set_translation_m(v.translation_m);
    verdict->set_rotation_rad(v.rotation_rad);
    verdict->set_max_displacement_m(v.max_displacement_m);
    verdict->set_rms_m(v.rms_m);
    verdict->set_alarm(v.alarm);
    verdict->set_time_us(v.time_us);
  }
  return out;
}

absl::StatusOr<store::Catalog> FromProto(const v1::ExportedCatalog& in) {
  store::Catalog c;
  for (const auto* list : {&in.resources(), &in.history()}) {
    for (const v1::ExportedResource& r : *list) {
      absl::StatusOr<store::StoredResource> resource = FromProto(r);
      if (!resource.ok()) return resource.status();
      (list == &in.resources() ? c.resources : c.history).push_back(*std::move(resource));
    }
  }
  for (const auto& m : in.meshes()) c.meshes.push_back({m.sha256(), m.data()});
  for (const auto& r : in.references()) c.refs.emplace_back(r.from(), r.to());
  for (const auto& t : in.cell_tokens()) c.tokens.push_back({t.cell(), t.token_sha256(), t.create_time_us()});
  for (const auto& o : in.pick_outcomes()) {
    c.outcomes.push_back(
        {o.cell(), o.part(), o.grasp_point(), o.success(), o.reason(), o.x_m(), o.y_m(), o.z_m(), o.time_us(),
         !o.not_attempted(), o.report_id()});
  }
  for (const auto& v : in.drift_verdicts()) {
    if (v.cell().empty() || v.calibration().empty()) {
      return absl::InvalidArgumentError("the catalog has a drift verdict without cell or calibration");
    }
    c.drift_verdicts.push_back({v.cell(), v.calibration(), v.calibration_revision(), v.translation_m(),
                                v.rotation_rad(), v.max_displacement_m(), v.rms_m(), v.alarm(), v.time_us()});
  }
  return c;
}

}  // namespace

absl::StatusOr<std::string> CatalogToJson(const store::Catalog& catalog, int schema_version) {
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  const auto status = google::protobuf::util::MessageToJsonString(ToProto(catalog, schema_version), &json, options);
  if (!status.ok()) return absl::InternalError(absl::StrCat("cannot write the catalog as JSON: ", status.ToString()));
  json.push_back('\n');
  return json;
}

absl::StatusOr<store::Catalog> CatalogFromJson(std::string_view json, int schema_version) {
  v1::ExportedCatalog in;
  const auto status = google::protobuf::util::JsonStringToMessage(
      google::protobuf::StringPiece(json.data(), json.size()), &in);
  if (!status.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("the file is not a catalog written by binpick admin export: ",
                                                   status.ToString()));
  }
  if (in.schema_version() > schema_version) {
    return absl::InvalidArgumentError(absl::StrCat("the catalog was exported from schema version ",
                                                   in.schema_version(), " but this binpickd knows only up to ",
                                                   schema_version, ": import it with that newer binpickd"));
  }
  return FromProto(in);
}

}  // namespace binpick::server
