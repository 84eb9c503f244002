#pragma once
// Test helper: runs the real binpickd binary on a free loopback port with a database in a temporary folder.
// Not thread-safe; one per test.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "clients/cpp/binpick_client.h"

namespace binpick::testing {

inline constexpr char kAdminToken[] = "test-admin-token";

// A fresh temporary directory, removed at destruction.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "binpick-test-XXXXXX").string();
    path_ = mkdtemp(tmpl.data());
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

class BinpickdProcess {
 public:
  // Starts binpickd with --db `db_path` and the extra flags; waits until it serves. Check ok() / exit_code().
  // `db_path` may be a postgresql:// URI: the port and log files then go to the temporary directory.
  BinpickdProcess(const std::string& db_path, std::vector<std::string> extra_flags = {}) : db_path_(db_path) {
    std::string files = db_path;
    if (db_path.rfind("postgres", 0) == 0) {
      static int counter = 0;
      files = (std::filesystem::temp_directory_path() /
               ("binpickd-" + std::to_string(getpid()) + "-" + std::to_string(counter++))).string();
      remove_files_ = true;
    }
    port_file_ = files + ".port";
    log_file_ = files + ".log";
    std::filesystem::remove(port_file_);
    std::vector<std::string> args = {BINPICKD_PATH, "--db", db_path, "--admin-token", kAdminToken, "--port-file",
                                     port_file_};
    // --listen and --log-level have defaults here unless the test gives its own (binpickd takes each once).
    for (const char* flag : {"--listen", "--log-level"}) {
      if (std::find(extra_flags.begin(), extra_flags.end(), flag) != extra_flags.end()) continue;
      args.insert(args.end(), {flag, std::string(flag) == "--listen" ? "127.0.0.1:0" : "warn"});
    }
    args.insert(args.end(), extra_flags.begin(), extra_flags.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {
      // open + dup2, not freopen: only async-signal-safe calls between fork and exec (another thread of the
      // test may hold a stdio lock), and nothing of the parent's stdio buffers reaches the log.
      const int log_fd = open(log_file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (log_fd >= 0) {
        dup2(log_fd, STDERR_FILENO);
        dup2(log_fd, STDOUT_FILENO);
      }
      execv(argv[0], argv.data());
      _exit(127);
    }
    // A bound, not a wait (the loop returns as soon as the port file is there): 60 s, as under `nice` and a load of
    // 30+ a start has taken over 20 s (the 1000-kill run stopped at restart 9 with 20).
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
      std::ifstream in(port_file_);
      if (in >> port_) return;
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  ~BinpickdProcess() {
    Stop();
    if (remove_files_) {
      std::filesystem::remove(port_file_);
      std::filesystem::remove(log_file_);
    }
  }

  bool ok() const { return port_ > 0 && pid_ > 0; }
  int exit_code() const { return exit_code_; }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string log() const {
    std::ifstream in(log_file_);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }

  // Waits until the log holds `text` (true) or `timeout` passed (false). Tests that must act while a call is
  // running use a line the call logs at its start instead of a sleep (a faster machine finishes the call sooner).
  bool WaitForLog(const std::string& text, std::chrono::milliseconds timeout = std::chrono::seconds(20)) const {
    for (const auto until = std::chrono::steady_clock::now() + timeout; std::chrono::steady_clock::now() < until;) {
      if (log().find(text) != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }

  // A client with the given token (default: admin).
  client::Client NewClient(const std::string& token = kAdminToken) const {
    client::ClientOptions options;
    options.address = address();
    options.token = token;
    options.timeout = std::chrono::seconds(20);
    return client::Client(options);
  }

  // SIGTERM and wait (graceful), or SIGKILL with `hard`.
  void Stop(bool hard = false) {
    if (pid_ <= 0) return;
    kill(pid_, hard ? SIGKILL : SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }

 private:
  std::string db_path_, port_file_, log_file_;
  bool remove_files_ = false;  // they are not beside a database file
  pid_t pid_ = -1;
  int port_ = 0;
  int exit_code_ = -1;
};

}  // namespace binpick::testing
