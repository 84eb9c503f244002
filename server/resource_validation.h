#pragma once
// Validation of binpick.v1 resources before they are stored: names, poses, symmetries, sizes, and meshes
// (imported with assimp; their MeshInfo is filled in). Every failure is InvalidArgument (or ResourceExhausted
// for oversize meshes) naming the field and what to do.

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "binpick/v1/calibrations.pb.h"
#include "binpick/v1/cells.pb.h"
#include "binpick/v1/grippers.pb.h"
#include "binpick/v1/parts.pb.h"
#include "engine/common/stop_check.h"
#include "engine/mesh/mesh_import.h"
#include "server/store/store.h"

namespace binpick::server {

// The id part of a resource name: [a-z0-9][a-z0-9._-]{0,62}.
absl::Status ValidateId(const std::string& id, const char* what);
// Splits "collection/id" (or "cells/c/calibrations/k"): InvalidArgument when malformed.
absl::StatusOr<std::string> IdOf(const std::string& name, const std::string& collection);
// "cells/{cell}" of "cells/{cell}/calibrations/{calibration}".
absl::StatusOr<std::string> CellOfCalibration(const std::string& name);

// The engine mesh (metres) of an API mesh with its bytes. Errors name `field`; `stop` as for ImportMesh (its
// status is returned as it is).
absl::StatusOr<TriangleMesh> ImportApiMesh(const binpick::v1::Mesh& mesh, const char* field,
                                           const MeshImportLimits& limits = {}, const StopCheck& stop = {});

// Imports mesh->data (when present), fills mesh->info, and appends its bytes to `blobs`.
// A mesh without data is valid only when `required` is false and it carries info.sha256 of a stored mesh.
absl::Status ImportMeshField(binpick::v1::Mesh* mesh, const char* field, bool required,
                             const MeshImportLimits& limits, std::vector<store::MeshBlob>* blobs,
                             const StopCheck& stop = {});

// Each checks every field of a complete resource (after an update mask has been applied).
absl::Status ValidatePart(const binpick::v1::Part& part);
absl::Status ValidateGripper(const binpick::v1::Gripper& gripper);
absl::Status ValidateCell(const binpick::v1::Cell& cell);
absl::Status ValidateCalibration(const binpick::v1::Calibration& calibration);

}  // namespace binpick::server
