#include "clients/cell/gripper_kind_lookup.h"

namespace binpick::cell {
namespace {

absl::Status FromGrpc(const grpc::Status& rpc) {
  return absl::Status(static_cast<absl::StatusCode>(static_cast<int>(rpc.error_code())), rpc.error_message());
}

}  // namespace

absl::StatusOr<GripperKind> LookUpGripperKind(client::Client& vision, const std::string& cell,
                                              const std::string& gripper) {
  GripperKind kind;
  kind.gripper = gripper;
  if (kind.gripper.empty()) {
    binpick::v1::GetCellRequest request;
    request.set_name(cell);
    binpick::v1::Cell cell_resource;
    const grpc::Status rpc = vision.cells().GetCell(vision.NewContext().get(), request, &cell_resource);
    if (!rpc.ok()) return FromGrpc(rpc);
    kind.gripper = cell_resource.default_gripper();
  }
  if (kind.gripper.empty()) return absl::NotFoundError("no gripper");
  binpick::v1::GetGripperRequest request;
  request.set_name(kind.gripper);
  binpick::v1::Gripper gripper_resource;
  const grpc::Status rpc = vision.grippers().GetGripper(vision.NewContext().get(), request, &gripper_resource);
  if (!rpc.ok()) return FromGrpc(rpc);
  kind.vacuum = gripper_resource.kind() == binpick::v1::GRIPPER_KIND_VACUUM;
  return kind;
}

}  // namespace binpick::cell
