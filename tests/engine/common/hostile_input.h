#pragma once
// Test helpers for hostile inputs: a decompression-bomb PNG (tiny file, huge declared image) and a forked child with
// a bounded address space, so that a test can show a decoder allocating what a header declares without taking the
// machine down.

#include <sys/resource.h>
#include <unistd.h>
#include <zlib.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "absl/status/status.h"

namespace binpick::testing {

inline void AppendBigEndian32(std::string* out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out->push_back(static_cast<char>((v >> shift) & 0xFF));
}

// Appends a PNG chunk: length, type, data, CRC-32 over type + data.
inline void AppendPngChunk(std::string* png, const char* type, const std::string& data) {
  AppendBigEndian32(png, static_cast<uint32_t>(data.size()));
  const std::string typed = std::string(type, 4) + data;
  png->append(typed);
  AppendBigEndian32(png, static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(typed.data()),
                                                     static_cast<uInt>(typed.size()))));
}

// A valid gray PNG of width x height pixels of `bit_depth` bits, every pixel 0. All rows are identical, so zlib is
// asked to compress only three chunks of rows (with a full flush, which resets its state: identical input gives
// identical output) and the stream is the first chunk followed by copies of the second; the Adler-32 of n zero
// bytes is (n mod 65521) << 16 | 1. 32768 x 32768 x 16 bit (2 GiB of pixels) gives a ~2 MB file in ~50 ms.
inline std::string ZeroPng(uint32_t width, uint32_t height, int bit_depth) {
  const uint64_t row_bytes = 1 + (uint64_t{width} * bit_depth + 7) / 8;  // filter byte + samples
  uint32_t rows_per_chunk = 1;
  while (rows_per_chunk < 64 && height % (2 * rows_per_chunk) == 0) rows_per_chunk *= 2;
  const std::string chunk(row_bytes * rows_per_chunk, '\0');
  z_stream z{};
  deflateInit(&z, 9);
  std::string out_chunk[3];
  for (std::string& out : out_chunk) {
    out.resize(deflateBound(&z, chunk.size()) + 64);
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(chunk.data()));
    z.avail_in = static_cast<uInt>(chunk.size());
    z.next_out = reinterpret_cast<Bytef*>(out.data());
    z.avail_out = static_cast<uInt>(out.size());
    deflate(&z, Z_FULL_FLUSH);
    out.resize(out.size() - z.avail_out);
  }
  std::string tail(64, '\0');
  z.next_in = nullptr;
  z.avail_in = 0;
  z.next_out = reinterpret_cast<Bytef*>(tail.data());
  z.avail_out = static_cast<uInt>(tail.size());
  deflate(&z, Z_FINISH);
  tail.resize(tail.size() - z.avail_out - 4);  // drop zlib's Adler-32 of the three chunks it saw
  deflateEnd(&z);
  EXPECT_EQ(out_chunk[1], out_chunk[2]) << "zlib's output after a full flush is not reproducible";
  const uint32_t chunks = height / rows_per_chunk;
  std::string idat = out_chunk[0];
  for (uint32_t i = 1; i < chunks; ++i) idat += out_chunk[1];
  idat += tail;
  AppendBigEndian32(&idat, static_cast<uint32_t>(((row_bytes * height) % 65521) << 16 | 1));
  std::string ihdr;
  AppendBigEndian32(&ihdr, width);
  AppendBigEndian32(&ihdr, height);
  ihdr += std::string{static_cast<char>(bit_depth), 0 /* gray */, 0, 0, 0};
  std::string png("\x89PNG\r\n\x1a\n", 8);
  AppendPngChunk(&png, "IHDR", ihdr);
  AppendPngChunk(&png, "IDAT", idat);
  AppendPngChunk(&png, "IEND", "");
  return png;
}

// In a forked child (a gtest death test), limits the address space to what the process maps now plus `headroom`,
// so that an allocation of what a hostile header declares fails instead of exhausting the machine.
inline void LimitAddressSpaceToCurrentPlus(uint64_t headroom_bytes) {
  std::ifstream statm("/proc/self/statm");
  uint64_t pages = 0;
  statm >> pages;
  const uint64_t limit = pages * static_cast<uint64_t>(sysconf(_SC_PAGESIZE)) + headroom_bytes;
  rlimit rl{limit, limit};
  setrlimit(RLIMIT_AS, &rl);
}

// Ends a death-test child with the status code as exit code, so the parent can assert on it.
[[noreturn]] inline void ExitWithStatusCode(const absl::Status& status) {
  std::_Exit(static_cast<int>(status.code()));
}

}  // namespace binpick::testing
