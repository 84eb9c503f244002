#pragma once
// Test helper: a process's memory figures from /proc/PID/status (Linux), KiB; -1 when unreadable.

#include <sys/types.h>

#include <cstdint>
#include <fstream>
#include <string>

namespace binpick::testing {

// `field` is "VmRSS:" (resident now) or "VmHWM:" (the most it ever held).
inline int64_t ProcessStatusKib(pid_t pid, const std::string& field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field, 0) == 0) return std::stoll(line.substr(field.size()));
  }
  return -1;
}

}  // namespace binpick::testing
