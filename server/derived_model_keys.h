#pragma once
// Cache keys of derived models by content (DESIGN.md "Engine principles"): what the model is built from, never the
// resource's name + revision (a resource deleted and created again under the same name restarts at revision 1, and
// its old model would be served). Built from the basic view (no mesh bytes): meshes by their SHA-256.

#include <string>

#include "binpick/v1/grippers.pb.h"
#include "binpick/v1/parts.pb.h"

namespace binpick::server {

// The imported mesh: its bytes' SHA-256, format and unit. Empty when the mesh carries no SHA-256 (not stored).
std::string MeshContentKey(const binpick::v1::Mesh& mesh);

// A part's mesh in O and its 3D voting model (mesh + symmetry). Empty when the mesh has no SHA-256.
std::string PartModelContentKey(const binpick::v1::Part& part);

// A part's 2D template source: a mask (its bytes are not in the basic view, so name, revision and creation time
// stand for them: a re-created part has another creation time) or else the mesh; plus two_sided.
std::string PartTemplateContentKey(const binpick::v1::Part& part);

// A gripper's collision model: the mesh it collides with (collision mesh, else mesh), X_TM and contact zones.
// Empty when that mesh has no SHA-256.
std::string GripperModelContentKey(const binpick::v1::Gripper& gripper);

}  // namespace binpick::server
