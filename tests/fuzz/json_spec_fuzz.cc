// Fuzz target: the CLI's JSON files (clients/cpp/resource_files: LoadSpecFile for part, gripper, cell and
// calibration specs, LoadGraspPointsFile for grasp-point files). Input: kind byte, then the file's text, served
// from a memfd so the real file-reading functions run. What a spec parses to must print and parse back (ToJson ->
// FromJson), as `binpick get` output is fed to `binpick update`.
#include <sys/mman.h>
#include <unistd.h>

#include <memory>
#include <string>

#include "binpick/v1/calibrations.pb.h"
#include "binpick/v1/cells.pb.h"
#include "binpick/v1/grippers.pb.h"
#include "binpick/v1/parts.pb.h"
#include "clients/cpp/json_format.h"
#include "clients/cpp/resource_files.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

// A file holding `text`, closed at scope end; path() is its /proc/self/fd name.
class MemoryFile {
 public:
  explicit MemoryFile(const std::string& text) : fd_(memfd_create("binpick_fuzz", 0)) {
    size_t written = 0;
    while (fd_ >= 0 && written < text.size()) {
      const ssize_t n = write(fd_, text.data() + written, text.size() - written);
      if (n <= 0) break;
      written += static_cast<size_t>(n);
    }
  }
  ~MemoryFile() {
    if (fd_ >= 0) close(fd_);
  }
  std::string path() const { return "/proc/self/fd/" + std::to_string(fd_); }

 private:
  int fd_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  binpick::fuzz::FuzzInput input(data, size);
  const uint8_t kind = input.Byte() % 5;
  const MemoryFile file(input.Rest());
  std::unique_ptr<google::protobuf::Message> message;
  switch (kind) {
    case 0: message = std::make_unique<binpick::v1::Part>(); break;
    case 1: message = std::make_unique<binpick::v1::Gripper>(); break;
    case 2: message = std::make_unique<binpick::v1::Cell>(); break;
    case 3: message = std::make_unique<binpick::v1::Calibration>(); break;
    default: {
      binpick::v1::Part part;
      (void)binpick::client::LoadGraspPointsFile(file.path(), &part);
      return 0;
    }
  }
  if (!binpick::client::LoadSpecFile(file.path(), message.get()).ok()) return 0;
  std::unique_ptr<google::protobuf::Message> again(message->New());
  binpick::fuzz::Require(binpick::client::FromJson(binpick::client::ToJson(*message), again.get()).ok());
  return 0;
}
