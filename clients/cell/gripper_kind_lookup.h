#pragma once
// The cell asks the server which kind of gripper it works with: a suction cup driven with close/open would hold
// nothing. Thread-safe as the client is.

#include <string>

#include "absl/status/statusor.h"
#include "clients/cpp/binpick_client.h"

namespace binpick::cell {

// The gripper a cell loop uses, as the server has it.
struct GripperKind {
  std::string gripper;   // "grippers/{gripper}"
  bool vacuum = false;   // GRIPPER_KIND_VACUUM: suction on/off instead of close/open
};

// The kind of `gripper` ("grippers/{gripper}"), or when that is empty of the default gripper of `cell`. NotFound
// "no gripper" when the cell has no default gripper; a failed call gives its gRPC code and message unchanged.
absl::StatusOr<GripperKind> LookUpGripperKind(client::Client& vision, const std::string& cell,
                                              const std::string& gripper);

}  // namespace binpick::cell
