#include "engine/mesh/upload_only_io_system.h"

#include <algorithm>
#include <cstring>
#include <utility>

namespace binpick {
namespace {

// A read-only stream over bytes it does not own. Read of size 0 reads nothing (assimp's MemoryIOStream asserts).
class ByteStream : public Assimp::IOStream {
 public:
  explicit ByteStream(std::string_view bytes) : bytes_(bytes) {}
  size_t Read(void* buffer, size_t size, size_t count) override {
    if (size == 0 || buffer == nullptr) return 0;
    const size_t n = std::min(count, (bytes_.size() - position_) / size);
    std::memcpy(buffer, bytes_.data() + position_, n * size);
    position_ += n * size;
    return n;
  }
  size_t Write(const void*, size_t, size_t) override { return 0; }
  aiReturn Seek(size_t offset, aiOrigin origin) override {
    size_t target = 0;
    if (origin == aiOrigin_SET) {
      target = offset;
    } else if (origin == aiOrigin_CUR) {
      if (offset > bytes_.size() - position_) return AI_FAILURE;
      target = position_ + offset;
    } else {
      if (offset > bytes_.size()) return AI_FAILURE;
      target = bytes_.size() - offset;
    }
    if (target > bytes_.size()) return AI_FAILURE;
    position_ = target;
    return AI_SUCCESS;
  }
  size_t Tell() const override { return position_; }
  size_t FileSize() const override { return bytes_.size(); }
  void Flush() override {}

 private:
  std::string_view bytes_;
  size_t position_ = 0;
};

}  // namespace

UploadOnlyIOSystem::UploadOnlyIOSystem(std::string_view bytes, std::string name)
    : bytes_(bytes), name_(std::move(name)) {}

bool UploadOnlyIOSystem::Exists(const char* path) const {
  if (path != nullptr && name_ == path) return true;
  refused_paths_.emplace_back(path == nullptr ? "" : path);
  return false;
}

Assimp::IOStream* UploadOnlyIOSystem::Open(const char* path, const char* mode) {
  const bool read_only = mode != nullptr && std::strchr(mode, 'w') == nullptr && std::strchr(mode, 'a') == nullptr &&
                         std::strchr(mode, '+') == nullptr;
  if (path != nullptr && name_ == path && read_only) return new ByteStream(bytes_);
  refused_paths_.emplace_back(path == nullptr ? "" : path);
  return nullptr;
}

void UploadOnlyIOSystem::Close(Assimp::IOStream* stream) { delete stream; }

}  // namespace binpick
