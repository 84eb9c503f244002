#pragma once
// Splits a fuzzer's byte string into the arguments of a parser: a few leading bytes steer options (format, sizes,
// flags), the rest is the data. Reads past the end give zeros, so every input is a valid call. Used by the
// libFuzzer entry points in tests/fuzz; not thread-safe.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

namespace binpick::fuzz {

class FuzzInput {
 public:
  FuzzInput(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  uint8_t Byte() { return at_ < size_ ? data_[at_++] : 0; }
  uint16_t Uint16() { return static_cast<uint16_t>(Byte() | (Byte() << 8)); }
  float Float() {
    uint32_t bits = 0;
    for (int i = 0; i < 4; ++i) bits |= uint32_t{Byte()} << (8 * i);
    float value;
    std::memcpy(&value, &bits, 4);
    return value;
  }
  // One of `values`, picked by the next byte.
  template <typename T, size_t N>
  T Pick(const T (&values)[N]) { return values[Byte() % N]; }
  // Everything not read yet.
  std::string Rest() {
    const size_t from = at_ < size_ ? at_ : size_;
    at_ = size_;
    return std::string(reinterpret_cast<const char*>(data_) + from, size_ - from);
  }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t at_ = 0;
};

// Stops the process like a crash, so that libFuzzer (and the ctest replay) report a broken invariant of a parser's
// result as they report a memory error.
inline void Require(bool invariant) {
  if (!invariant) __builtin_trap();
}

}  // namespace binpick::fuzz
