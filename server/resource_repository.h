#pragma once
// Typed access to the store for the four resource kinds: validation, mesh import, revisions, history, update
// masks and views in one generic place, so each gRPC method stays a thin adapter.
// Thread-safe (stateless over the thread-safe Store).

#include <string>
#include <utility>
#include <vector>

#include <google/protobuf/field_mask.pb.h>

#include "absl/status/statusor.h"
#include "binpick/v1/calibrations.pb.h"
#include "binpick/v1/cells.pb.h"
#include "binpick/v1/common.pb.h"
#include "binpick/v1/grippers.pb.h"
#include "binpick/v1/parts.pb.h"
#include "engine/common/stop_check.h"
#include "engine/mesh/mesh_import.h"
#include "server/server_metrics.h"
#include "server/store/store.h"

namespace binpick::server {

// One page of a listing.
template <typename Msg>
struct Page {
  std::vector<Msg> items;
  std::string next_page_token;
};

class ResourceRepository {
 public:
  ResourceRepository(store::Store* store, MeshImportLimits mesh_limits)
      : store_(store), mesh_limits_(mesh_limits) {}

  // `full` = with mesh and template bytes. NotFound for unknown names or revisions.
  template <typename Msg>
  absl::StatusOr<Msg> Get(const std::string& name, int64_t revision, bool full) const;
  // parent: "" for top-level collections, "cells/{cell}" for calibrations. page_size 0 = 50, max 1000.
  template <typename Msg>
  absl::StatusOr<Page<Msg>> List(const std::string& parent, int page_size, const std::string& page_token,
                                 bool full) const;
  // Validates and stores a new resource named `name`. `token_sha256` only for cells. `stop` (the call's deadline
  // and cancellation) is asked during the mesh imports and right before the write: when it says stop, nothing is
  // written and its status is returned.
  template <typename Msg>
  absl::StatusOr<Msg> Create(Msg msg, const std::string& name, const std::string& parent,
                             const std::string& token_sha256 = {}, const StopCheck& stop = {}) const;
  // Applies `mask` (empty = every field set in `patch`) onto the stored resource, validates and stores it as
  // revision + 1. patch.revision() != 0 must equal the stored revision (Aborted otherwise). `stop` as for Create.
  template <typename Msg>
  absl::StatusOr<Msg> Update(const Msg& patch, const google::protobuf::FieldMask& mask,
                             const StopCheck& stop = {}) const;
  absl::Status Delete(const std::string& name) const {
    return TimedDatabaseCall(metrics_, "delete", [&] { return store_->Delete(name); });
  }

  store::Store* store() const { return store_; }
  // Store accesses made through the repository are timed into `metrics` (null: not timed). Set before serving.
  void set_metrics(ServerMetrics* metrics) { metrics_ = metrics; }
  ServerMetrics* metrics() const { return metrics_; }

 private:
  template <typename Msg>
  absl::StatusOr<Msg> Decode(const store::StoredResource& stored, bool full) const;
  // Validates `msg`, imports its meshes and writes it (plus `extra` writes) atomically.
  template <typename Msg>
  absl::StatusOr<Msg> Store(Msg msg, store::ResourceWrite write, std::vector<store::ResourceWrite> extra,
                            const StopCheck& stop) const;
  // Calibrations: writes that deactivate the cell's other active calibrations of the same kind.
  absl::StatusOr<std::vector<store::ResourceWrite>> Deactivations(const binpick::v1::Calibration& c) const;

  store::Store* store_;
  MeshImportLimits mesh_limits_;
  ServerMetrics* metrics_ = nullptr;
};

}  // namespace binpick::server
