// Fuzz target: the TCP line driver's frame templates (TcpLineDriver::FormatFrame: "{x_mm:.2f},{gripper}\n", from the
// cell's configuration). Input: the values of x_mm, speed_pct and seq (float32 each), then the template.
#include <map>
#include <string>

#include "clients/cell/tcp_line_driver.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  binpick::fuzz::FuzzInput input(data, size);
  std::map<std::string, double> numbers;
  numbers["x_mm"] = input.Float();
  numbers["speed_pct"] = input.Float();
  numbers["seq"] = input.Float();
  const std::map<std::string, std::string> words = {{"gripper", "CLOSE"}};
  const std::string templ = input.Rest();
  absl::StatusOr<std::string> frame = binpick::cell::TcpLineDriver::FormatFrame(templ, numbers, words);
  // Every field expands to at most 64 characters (a number) or a word; literal text is copied once.
  if (frame.ok()) binpick::fuzz::Require(frame->size() <= 64 * templ.size() + 1);
  return 0;
}
