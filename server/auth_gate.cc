#include "server/auth_gate.h"

#include <optional>
#include <string>

#include <grpc/slice.h>
#include <spdlog/spdlog.h>

namespace binpick::server {
namespace {

std::string_view SliceView(const grpc_slice& slice) {
  return std::string_view(reinterpret_cast<const char*>(GRPC_SLICE_START_PTR(slice)), GRPC_SLICE_LENGTH(slice));
}

std::optional<std::string_view> FindMetadata(const grpc_metadata* md, size_t num_md, std::string_view key) {
  for (size_t i = 0; i < num_md; ++i) {
    if (SliceView(md[i].key) == key) return SliceView(md[i].value);
  }
  return std::nullopt;
}

// The transport of the call for the log line ("insecure" or "ssl"; the core auth context has no peer address).
std::string TransportSecurityOf(const grpc_auth_context* context) {
  grpc_auth_property_iterator it = grpc_auth_context_find_properties_by_name(context, "transport_security_type");
  const grpc_auth_property* type = grpc_auth_property_iterator_next(&it);
  return type != nullptr ? std::string(type->value, type->value_length) : std::string("?");
}

// Runs in gRPC's server-auth filter, synchronously (the token check is a hash and one indexed SQLite read).
void ProcessMetadata(void* state, grpc_auth_context* context, const grpc_metadata* md, size_t num_md,
                     grpc_process_auth_metadata_done_cb done, void* user_data) {
  const auto* gate = static_cast<const AuthGate*>(state);
  const std::string_view path = FindMetadata(md, num_md, ":path").value_or("");
  const absl::Status status = gate->Check(path, FindMetadata(md, num_md, "authorization"));
  if (status.ok()) {
    done(user_data, nullptr, 0, nullptr, 0, GRPC_STATUS_OK, nullptr);
    return;
  }
  // The handler never runs for this call, so this is its log line.
  const std::string message(status.message());
  spdlog::warn("rpc refused before its body was read: path={} transport={} status={} message={}", std::string(path),
               TransportSecurityOf(context), absl::StatusCodeToString(status.code()), message);
  done(user_data, nullptr, 0, nullptr, 0, static_cast<grpc_status_code>(status.code()), message.c_str());
}

}  // namespace

grpc_auth_metadata_processor AuthGate::Processor() const {
  grpc_auth_metadata_processor processor;
  processor.process = &ProcessMetadata;
  processor.destroy = nullptr;  // the gate outlives the server
  processor.state = const_cast<AuthGate*>(this);
  return processor;
}

bool AuthGate::IsOpenMethod(std::string_view path) {
  return path.rfind("/grpc.health.v1.Health/", 0) == 0 ||
         path.rfind("/grpc.reflection.v1alpha.ServerReflection/", 0) == 0 ||
         path.rfind("/grpc.reflection.v1.ServerReflection/", 0) == 0;
}

absl::Status AuthGate::Check(std::string_view path, std::optional<std::string_view> authorization) const {
  if (IsOpenMethod(path)) return absl::OkStatus();
  absl::StatusOr<Principal> who = auth_->AuthenticateHeader(authorization);
  // Refused, also when the token cannot be looked up (the store's code, e.g. UNAVAILABLE): a call is never let
  // through unchecked.
  return who.ok() ? absl::OkStatus() : who.status();
}

}  // namespace binpick::server
