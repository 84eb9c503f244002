// Fuzz target: what a robot controller sends back to the cell drivers, over a real loopback connection (the parsers
// are not separable functions yet, see README): the UR secondary-interface package stream (UrScriptDriver::Drain:
// runtime-exception messages, other packages skipped) and the TCP line driver's reply lines ("OK", "OK HOLDING",
// "ERR <text>"). Input: driver byte (even UR, odd TCP line), then the bytes the robot sends before the command.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>

#include "clients/cell/tcp_connection.h"
#include "clients/cell/tcp_line_driver.h"
#include "clients/cell/ur_script_driver.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

using binpick::cell::TcpConnection;
using binpick::cell::TcpListener;

TcpListener& Robot() {
  static std::unique_ptr<TcpListener> listener = [] {
    auto l = TcpListener::Listen("127.0.0.1", 0);
    if (!l.ok()) std::abort();
    return std::move(*l);
  }();
  return *listener;
}

// Connects `driver` and runs one command while the robot sends `reply`: the UR controller streams its packages
// unasked (sent first), a line robot answers the frame (read first; then the robot closes, so a reply without a
// line end ends the wait at once).
template <typename Driver>
void Exchange(Driver& driver, const std::string& reply, bool answer_after_frame) {
  if (!driver.Connect().ok()) return;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  absl::StatusOr<TcpConnection> robot = Robot().Accept(deadline);
  if (!robot.ok()) return;
  if (!answer_after_frame && !reply.empty() && !robot->SendAll(reply).ok()) return;
  std::thread answer;
  if (answer_after_frame) {
    answer = std::thread([&] {
      if (robot->ReadLine(deadline).ok()) (void)robot->SendAll(reply);
      robot->Close();
    });
  }
  (void)driver.Gripper(binpick::cell::GripperCommand::kClose);
  if (answer.joinable()) answer.join();
  const binpick::cell::RobotStatus status = driver.Status();
  if (std::getenv("BINPICK_FUZZ_VERBOSE") != nullptr) std::fprintf(stderr, "  driver: %s\n", status.error.c_str());
  binpick::fuzz::Require(!status.failed || !status.error.empty());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  binpick::fuzz::FuzzInput input(data, size);
  const bool ur = (input.Byte() & 1) == 0;
  const std::string reply = input.Rest();
  if (ur) {
    binpick::cell::UrScriptDriverOptions options;
    options.port = Robot().port();
    options.completion = binpick::cell::UrScriptDriverOptions::Completion::kTimed;
    options.timed_margin = std::chrono::milliseconds(0);
    options.gripper_settle_s = 0;
    binpick::cell::UrScriptDriver driver(options);
    Exchange(driver, reply, false);
  } else {
    binpick::cell::TcpLineDriverOptions options;
    options.port = Robot().port();
    options.ack_timeout = std::chrono::milliseconds(2000);
    binpick::cell::TcpLineDriver driver(options);
    Exchange(driver, reply, true);
  }
  return 0;
}
