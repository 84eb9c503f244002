// binpick: command-line client of binpickd (catalog admin now; pick and calibrate come with their issues).
// Exit code: 0 on success, the gRPC status code (1..16) when the server refuses, 2 for local input errors.

#include <cstdio>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "clients/cpp/admin_commands.h"
#include "clients/cpp/binpick_client.h"
#include "clients/cpp/calibrate_commands.h"
#include "clients/cpp/json_format.h"
#include "clients/cpp/pick_commands.h"
#include "clients/cpp/replay_command.h"
#include "clients/cpp/resource_files.h"
#include "clients/cpp/teach_command.h"

namespace {

namespace v1 = binpick::v1;
using binpick::client::Client;
using binpick::client::ClientOptions;
using google::protobuf::FieldMask;
using google::protobuf::Message;

int Fail(const grpc::Status& status) {
  std::fprintf(stderr, "binpick: %s: %s\n", binpick::client::GrpcCodeName(status.error_code()),
               status.error_message().c_str());
  return static_cast<int>(status.error_code());
}

int FailLocal(const absl::Status& status) {
  std::fprintf(stderr, "binpick: %s\n", std::string(status.message()).c_str());
  return 2;
}

// Top-level fields set in `m`: the update mask of a patch.
void AddSetFields(const Message& m, FieldMask* mask) {
  std::vector<const google::protobuf::FieldDescriptor*> fields;
  m.GetReflection()->ListFields(m, &fields);
  for (const auto* f : fields) {
    if (f->name() != "name") mask->add_paths(f->name());
  }
}

struct Output {
  bool json = false;
  void Print(const Message& m) const {
    if (json) {
      std::cout << binpick::client::ToJson(m).dump(2) << "\n";
      return;
    }
    const auto* d = m.GetDescriptor();
    const auto* r = m.GetReflection();
    std::cout << r->GetString(m, d->FindFieldByName("name")) << "  revision "
              << r->GetInt64(m, d->FindFieldByName("revision"));
    if (const auto* f = d->FindFieldByName("display_name"); f != nullptr && !r->GetString(m, f).empty()) {
      std::cout << "  \"" << r->GetString(m, f) << "\"";
    }
    if (const auto* f = d->FindFieldByName("mesh"); f != nullptr && r->HasField(m, f)) {
      const auto& mesh = static_cast<const v1::Mesh&>(r->GetMessage(m, f));
      std::cout << "  mesh " << mesh.info().triangle_count() << " triangles, diameter "
                << mesh.info().diameter_m() * 1000.0 << " mm";
    }
    if (const auto* f = d->FindFieldByName("grasp_points"); f != nullptr) {
      std::cout << "  " << r->FieldSize(m, f) << " grasp points";
    }
    if (const auto* f = d->FindFieldByName("token"); f != nullptr && !r->GetString(m, f).empty()) {
      std::cout << "\ntoken: " << r->GetString(m, f) << "   (shown once: keep it)";
    }
    std::cout << "\n";
  }
};

// "bracket" or "parts/bracket" -> "parts/bracket".
std::string FullName(const std::string& collection, const std::string& id_or_name) {
  return id_or_name.rfind(collection + "/", 0) == 0 ? id_or_name : collection + "/" + id_or_name;
}

// The options every resource kind shares for create/update.
struct SpecOptions {
  std::string id, spec, display_name, mesh, units = "mm", grasps, kind, collision_mesh, default_part,
      default_gripper, robot, cell;
  int64_t expect_revision = 0;
};

// Builds the message from --spec and the flags; `mask` gets the fields the flags and the spec set.
absl::Status BuildPatch(const SpecOptions& o, Message* msg, FieldMask* mask) {
  if (!o.spec.empty()) {
    if (absl::Status s = binpick::client::LoadSpecFile(o.spec, msg); !s.ok()) return s;
  }
  auto set_string = [&](const char* field, const std::string& value) {
    if (value.empty()) return;
    msg->GetReflection()->SetString(msg, msg->GetDescriptor()->FindFieldByName(field), value);
  };
  set_string("display_name", o.display_name);
  if (auto* part = dynamic_cast<v1::Part*>(msg)) {
    if (!o.mesh.empty()) {
      absl::StatusOr<v1::Mesh> mesh = binpick::client::LoadMeshFile(o.mesh, o.units);
      if (!mesh.ok()) return mesh.status();
      *part->mutable_mesh() = std::move(*mesh);
    }
    if (!o.grasps.empty()) {
      if (absl::Status s = binpick::client::LoadGraspPointsFile(o.grasps, part); !s.ok()) return s;
      if (part->grasp_points().empty()) mask->add_paths("grasp_points");  // an empty list clears them
    }
  }
  if (auto* gripper = dynamic_cast<v1::Gripper*>(msg)) {
    if (!o.mesh.empty()) {
      absl::StatusOr<v1::Mesh> mesh = binpick::client::LoadMeshFile(o.mesh, o.units);
      if (!mesh.ok()) return mesh.status();
      *gripper->mutable_mesh() = std::move(*mesh);
    }
    if (!o.collision_mesh.empty()) {
      absl::StatusOr<v1::Mesh> mesh = binpick::client::LoadMeshFile(o.collision_mesh, o.units);
      if (!mesh.ok()) return mesh.status();
      *gripper->mutable_collision_mesh() = std::move(*mesh);
    }
    if (!o.kind.empty()) {
      if (absl::Status s = binpick::client::FromJson({{"kind", o.kind}}, gripper); !s.ok()) return s;
    }
  }
  if (auto* cell = dynamic_cast<v1::Cell*>(msg)) {
    if (!o.default_part.empty()) cell->set_default_part(FullName("parts", o.default_part));
    if (!o.default_gripper.empty()) cell->set_default_gripper(FullName("grippers", o.default_gripper));
    if (!o.robot.empty()) {
      if (absl::Status s = binpick::client::FromJson({{"robot_brand", o.robot}}, cell); !s.ok()) return s;
    }
  }
  AddSetFields(*msg, mask);
  return absl::OkStatus();
}

// Get/List/Create/Update/Delete of one resource kind, wired to CLI11 subcommands.
template <typename Msg>
struct ResourceCommands {
  const char* collection;
  std::function<grpc::Status(Client&, const std::string& name, int64_t revision, Msg*)> get;
  std::function<grpc::Status(Client&, const std::string& parent, int page_size, const std::string& token,
                             std::vector<Msg>*, std::string* next)>
      list;
  std::function<grpc::Status(Client&, const std::string& parent, const std::string& id, const Msg&, Msg*)> create;
  std::function<grpc::Status(Client&, const Msg&, const FieldMask&, Msg*)> update;
  std::function<grpc::Status(Client&, const std::string& name)> remove;
};

// The flags that fill a resource (create and update) for one collection.
void AddSpecFlags(CLI::App* cmd, const std::string& collection, SpecOptions* opts) {
  cmd->add_option("--spec", opts->spec, "JSON file of the resource (README: formats)");
  cmd->add_option("--display-name", opts->display_name, "human-readable name");
  if (collection == "parts" || collection == "grippers") {
    cmd->add_option("--mesh", opts->mesh, "mesh file (.stl .obj .ply .off .gltf .glb)");
    cmd->add_option("--units", opts->units, "mesh units: mm|m|cm|in")->capture_default_str();
  }
  if (collection == "parts") cmd->add_option("--grasps", opts->grasps, "grasp points JSON file");
  if (collection == "grippers") {
    cmd->add_option("--kind", opts->kind, "parallel|vacuum");
    cmd->add_option("--collision-mesh", opts->collision_mesh, "simplified mesh for collision tests");
  }
  if (collection == "cells") {
    cmd->add_option("--default-part", opts->default_part, "part id used when a request names none");
    cmd->add_option("--default-gripper", opts->default_gripper, "gripper id used when a request names none");
    cmd->add_option("--robot", opts->robot, "universal_robots|abb|kuka|fanuc|mitsubishi|generic");
  }
}

// `<collection> list`: one page, or every page with --all.
template <typename Msg>
void AddListCommand(CLI::App* group, const ResourceCommands<Msg>& rc, ClientOptions* client, Output* out,
                    int* exit_code, bool has_parent, const std::shared_ptr<SpecOptions>& opts) {
  auto page_size = std::make_shared<int>(0);
  auto page_token = std::make_shared<std::string>();
  auto all = std::make_shared<bool>(false);
  const std::string collection = rc.collection;
  CLI::App* list = group->add_subcommand("list", std::string("list ") + collection);
  list->add_option("--page-size", *page_size, "resources per page (0 = server default)");
  list->add_option("--page-token", *page_token, "token of the next page");
  list->add_flag("--all", *all, "follow next_page_token to the end");
  if (has_parent) list->add_option("--cell", opts->cell, "cell id")->required();
  list->callback([=, &rc]() {
    Client c(*client);
    std::string token = *page_token;
    nlohmann::json items = nlohmann::json::array();
    std::string next;
    do {
      std::vector<Msg> page;
      const grpc::Status status = rc.list(c, FullName("cells", opts->cell), *page_size, token, &page, &next);
      if (!status.ok()) { *exit_code = Fail(status); return; }
      for (const Msg& m : page) {
        if (out->json) items.push_back(binpick::client::ToJson(m)); else out->Print(m);
      }
      token = next;
    } while (*all && !token.empty());
    if (out->json) {
      nlohmann::json result{{collection, items}};
      if (!next.empty()) result["next_page_token"] = next;
      std::cout << result.dump(2) << "\n";
    } else if (!next.empty()) {
      std::cout << "next page: --page-token " << next << "\n";
    }
  });
}

template <typename Msg>
void AddResourceCommands(CLI::App& app, const char* help, const ResourceCommands<Msg>& rc, ClientOptions* client,
                         Output* out, int* exit_code, bool has_parent) {
  CLI::App* group = app.add_subcommand(rc.collection, help)->require_subcommand(1);
  auto opts = std::make_shared<SpecOptions>();
  auto name = std::make_shared<std::string>();
  auto revision = std::make_shared<int64_t>(0);
  const std::string collection = rc.collection;
  auto full_name = [collection, opts](const std::string& n) {
    if (collection == "calibrations") {
      return n.find('/') != std::string::npos ? n : FullName("cells", opts->cell) + "/calibrations/" + n;
    }
    return FullName(collection, n);
  };
  auto add_spec_flags = [&](CLI::App* cmd) { AddSpecFlags(cmd, collection, opts.get()); };
  CLI::App* create = group->add_subcommand("create", std::string("create one of ") + collection);
  create->add_option("--id", opts->id, "id: 1-63 of [a-z0-9._-]")->required();
  if (has_parent) create->add_option("--cell", opts->cell, "cell id")->required();
  add_spec_flags(create);
  create->callback([=, &rc]() {
    Msg msg, reply;
    FieldMask unused;
    if (absl::Status s = BuildPatch(*opts, &msg, &unused); !s.ok()) { *exit_code = FailLocal(s); return; }
    Client c(*client);
    const grpc::Status status = rc.create(c, FullName("cells", opts->cell), opts->id, msg, &reply);
    if (!status.ok()) { *exit_code = Fail(status); return; }
    out->Print(reply);
  });

  CLI::App* get = group->add_subcommand("get", std::string("show one of ") + collection);
  get->add_option("name", *name, "id or full name")->required();
  get->add_option("--revision", *revision, "an earlier revision (default: current)");
  if (has_parent) get->add_option("--cell", opts->cell, "cell id (when name is a bare id)");
  get->callback([=, &rc]() {
    Msg reply;
    Client c(*client);
    const grpc::Status status = rc.get(c, full_name(*name), *revision, &reply);
    if (!status.ok()) { *exit_code = Fail(status); return; }
    out->Print(reply);
  });

  AddListCommand(group, rc, client, out, exit_code, has_parent, opts);

  CLI::App* update = group->add_subcommand("update", std::string("change one of ") + collection);
  update->add_option("name", *name, "id or full name")->required();
  update->add_option("--expect-revision", opts->expect_revision, "refuse (ABORTED) unless this is the current revision");
  if (has_parent) update->add_option("--cell", opts->cell, "cell id (when name is a bare id)");
  add_spec_flags(update);
  update->callback([=, &rc]() {
    Msg msg, reply;
    FieldMask mask;
    if (absl::Status s = BuildPatch(*opts, &msg, &mask); !s.ok()) { *exit_code = FailLocal(s); return; }
    if (mask.paths().empty()) { *exit_code = FailLocal(absl::InvalidArgumentError("nothing to update: give --spec or a field flag")); return; }
    msg.GetReflection()->SetString(&msg, msg.GetDescriptor()->FindFieldByName("name"), full_name(*name));
    msg.GetReflection()->SetInt64(&msg, msg.GetDescriptor()->FindFieldByName("revision"), opts->expect_revision);
    Client c(*client);
    const grpc::Status status = rc.update(c, msg, mask, &reply);
    if (!status.ok()) { *exit_code = Fail(status); return; }
    out->Print(reply);
  });

  CLI::App* remove = group->add_subcommand("delete", std::string("delete one of ") + collection);
  remove->add_option("name", *name, "id or full name")->required();
  if (has_parent) remove->add_option("--cell", opts->cell, "cell id (when name is a bare id)");
  remove->callback([=, &rc]() {
    Client c(*client);
    const grpc::Status status = rc.remove(c, full_name(*name));
    if (!status.ok()) { *exit_code = Fail(status); return; }
    if (!out->json) std::cout << "deleted " << full_name(*name) << "\n"; else std::cout << "{}\n";
  });
}

// Wires the generated stub calls of one kind into ResourceCommands.
#define BINPICK_RESOURCE_COMMANDS(Msg, Plural, Singular, stub, collection_literal, list_field)                    \
  ResourceCommands<v1::Msg> {                                                                                     \
    collection_literal,                                                                                           \
        [](Client& c, const std::string& name, int64_t revision, v1::Msg* out) {                                 \
          v1::Get##Msg##Request req;                                                                              \
          req.set_name(name);                                                                                     \
          req.set_revision(revision);                                                                             \
          BINPICK_VIEW_BASIC(req);                                                                                \
          return c.stub().Get##Msg(c.NewContext().get(), req, out);                                              \
        },                                                                                                        \
        [](Client& c, const std::string& parent, int page_size, const std::string& token,                        \
           std::vector<v1::Msg>* items, std::string* next) {                                                      \
          v1::List##Plural##Request req;                                                                          \
          BINPICK_SET_PARENT(req, parent);                                                                        \
          req.set_page_size(page_size);                                                                           \
          req.set_page_token(token);                                                                              \
          v1::List##Plural##Response resp;                                                                        \
          grpc::Status s = c.stub().List##Plural(c.NewContext().get(), req, &resp);                               \
          items->assign(resp.list_field().begin(), resp.list_field().end());                                      \
          *next = resp.next_page_token();                                                                         \
          return s;                                                                                               \
        },                                                                                                        \
        [](Client& c, const std::string& parent, const std::string& id, const v1::Msg& msg, v1::Msg* out) {       \
          v1::Create##Msg##Request req;                                                                           \
          BINPICK_SET_PARENT(req, parent);                                                                        \
          req.set_##Singular##_id(id);                                                                            \
          *req.mutable_##Singular() = msg;                                                                        \
          return c.stub().Create##Msg(c.NewContext().get(), req, out);                                            \
        },                                                                                                        \
        [](Client& c, const v1::Msg& msg, const FieldMask& mask, v1::Msg* out) {                                  \
          v1::Update##Msg##Request req;                                                                           \
          *req.mutable_##Singular() = msg;                                                                        \
          *req.mutable_update_mask() = mask;                                                                      \
          return c.stub().Update##Msg(c.NewContext().get(), req, out);                                            \
        },                                                                                                        \
        [](Client& c, const std::string& name) {                                                                  \
          v1::Delete##Msg##Request req;                                                                           \
          req.set_name(name);                                                                                     \
          google::protobuf::Empty out;                                                                            \
          return c.stub().Delete##Msg(c.NewContext().get(), req, &out);                                           \
        },                                                                                                        \
  }

// Requests that have a parent / a view field get them; others ignore the macro.
template <typename R>
auto SetParent(R& r, const std::string& parent, int) -> decltype(r.set_parent(parent), void()) { r.set_parent(parent); }
template <typename R>
void SetParent(R&, const std::string&, long) {}
template <typename R>
auto SetBasicView(R& r, int) -> decltype(r.set_view(v1::VIEW_BASIC), void()) { r.set_view(v1::VIEW_BASIC); }
template <typename R>
void SetBasicView(R&, long) {}
#define BINPICK_SET_PARENT(req, parent) SetParent(req, parent, 0)
#define BINPICK_VIEW_BASIC(req) SetBasicView(req, 0)

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"binpick: client of the binpick vision server"};
  app.require_subcommand(1);
  ClientOptions client;
  Output out;
  int exit_code = 0;
  app.add_option("--server", client.address,
                 "binpickd address, dns:///name:port or a list a:p,b:p (round robin over the healthy ones)")
      ->envname("BINPICK_SERVER")->capture_default_str();
  app.add_option("--token", client.token, "bearer token (admin or cell)")->envname("BINPICK_TOKEN");
  app.add_option_function<int>(
         "--timeout-s", [&](int seconds) { client.timeout = std::chrono::seconds(seconds); },
         "deadline of each call, seconds (default 30)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--tls", client.tls, "connect with TLS");
  app.add_option_function<std::string>(
      "--ca-cert",
      [&](const std::string& path) {
        absl::StatusOr<std::string> pem = binpick::client::ReadFileBytes(path);
        if (!pem.ok()) throw CLI::ValidationError("--ca-cert", std::string(pem.status().message()));
        client.ca_cert_pem = *pem;
      },
      "PEM file of the CA that signed the server's certificate (TLS)");
  const auto read_pem = [](const char* flag, std::string* pem) {
    return [flag, pem](const std::string& path) {
      absl::StatusOr<std::string> bytes = binpick::client::ReadFileBytes(path);
      if (!bytes.ok()) throw CLI::ValidationError(flag, std::string(bytes.status().message()));
      *pem = *bytes;
    };
  };
  CLI::Option* tls_flag = app.get_option("--tls");
  CLI::Option* client_cert = app.add_option_function<std::string>(
      "--client-cert", read_pem("--client-cert", &client.client_cert_pem),
      "PEM certificate chain this client presents (mTLS; with --tls and --client-key)");
  CLI::Option* client_key = app.add_option_function<std::string>(
      "--client-key", read_pem("--client-key", &client.client_key_pem), "PEM private key of --client-cert");
  client_cert->needs(tls_flag)->needs(client_key);
  client_key->needs(client_cert);
  app.parse_complete_callback([&client] {
    if (const absl::StatusOr<std::string> target = binpick::client::ChannelTarget(client.address); !target.ok()) {
      throw CLI::ValidationError("--server", std::string(target.status().message()));
    }
    if (const std::string warning = binpick::client::PlaintextWarning(client); !warning.empty()) {
      std::cerr << "binpick: " << warning << "\n";
    }
  });
  app.add_flag("--json", out.json, "print results as JSON");
  app.fallthrough();
  binpick::client::AddPickCommands(app, &client, &out.json, &exit_code);
  binpick::client::AddCalibrateCommands(app.get_subcommand("calibrate"), &client, &out.json, &exit_code);
  binpick::client::AddAdminCommands(app, &client, &exit_code);
  binpick::client::AddReplayCommand(app, &client, &exit_code);

  static const auto parts = BINPICK_RESOURCE_COMMANDS(Part, Parts, part, parts, "parts", parts);
  static const auto grippers = BINPICK_RESOURCE_COMMANDS(Gripper, Grippers, gripper, grippers, "grippers", grippers);
  static const auto cells = BINPICK_RESOURCE_COMMANDS(Cell, Cells, cell, cells, "cells", cells);
  static const auto calibrations =
      BINPICK_RESOURCE_COMMANDS(Calibration, Calibrations, calibration, calibrations, "calibrations", calibrations);
  AddResourceCommands(app, "part models (CAD + grasp points)", parts, &client, &out, &exit_code, false);
  AddResourceCommands(app, "gripper models", grippers, &client, &out, &exit_code, false);
  AddResourceCommands(app, "robot cells", cells, &client, &out, &exit_code, false);
  AddResourceCommands(app, "calibrations of a cell", calibrations, &client, &out, &exit_code, true);
  binpick::client::AddTeachCommand(app.get_subcommand("parts"), &client, &out.json, &exit_code);

  CLI11_PARSE(app, argc, argv);
  // gRPC reports a TLS handshake the server refused as "failed to connect ... Socket closed": say what to check.
  if (exit_code == static_cast<int>(grpc::StatusCode::UNAVAILABLE) && client.tls) {
    std::cerr << "binpick: over TLS this is also a refused handshake: --ca-cert must be the CA of binpickd's "
                 "certificate"
              << (client.client_cert_pem.empty()
                      ? ", and a binpickd started with --tls-client-ca needs --client-cert and --client-key\n"
                      : ", and --client-cert must be signed by the CA of binpickd's --tls-client-ca\n");
  }
  return exit_code;
}
