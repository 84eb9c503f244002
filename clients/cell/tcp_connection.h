#pragma once
// A blocking TCP client connection and a loopback-or-any listener with deadlines, on POSIX sockets, for the robot
// drivers. Writes never raise SIGPIPE (MSG_NOSIGNAL). Connected sockets have TCP keepalive on (a peer that vanished
// without a FIN is noticed after about 11 s idle: 5 s + 3 probes 2 s apart) and a send timeout (a peer that stops
// reading cannot block a write forever). Reads are bounded: a line longer than max_line_bytes without a newline,
// or more than kMaxAvailableBytes in one ReadAvailable, is an error, not an ever-growing buffer. Not thread-safe;
// owns its file descriptor.

#include <chrono>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#include "clients/cell/bounded_resolve.h"

namespace binpick::cell {

class TcpConnection {
 public:
  static constexpr size_t kMaxLineBytes = 64 * 1024;          // default bound of ReadLine
  static constexpr size_t kMaxAvailableBytes = 4 * 1024 * 1024;  // bound of one ReadAvailable call
  static constexpr std::chrono::milliseconds kDefaultSendTimeout{5000};

  TcpConnection() = default;
  explicit TcpConnection(int fd) : fd_(fd) {}
  ~TcpConnection();
  TcpConnection(TcpConnection&& other) noexcept;
  TcpConnection& operator=(TcpConnection&& other) noexcept;
  TcpConnection(const TcpConnection&) = delete;
  TcpConnection& operator=(const TcpConnection&) = delete;

  // Connects to host:port (numeric or resolvable name) within `timeout`, name resolution included (bounded, see
  // bounded_resolve.h; `resolver` empty = ::getaddrinfo). Unavailable on failure.
  static absl::StatusOr<TcpConnection> Connect(const std::string& host, int port, std::chrono::milliseconds timeout,
                                               const AddressResolver& resolver = {});

  bool is_open() const { return fd_ >= 0; }
  void Close();
  // Keepalive and the send timeout (kDefaultSendTimeout unless set); Connect and Accept apply them.
  void ConfigureSocket(std::chrono::milliseconds send_timeout = kDefaultSendTimeout);
  // The numeric address of the peer ("127.0.0.1"), "" when unknown or closed.
  std::string PeerAddress() const;
  // Sends all bytes. Unavailable when the peer is gone, DeadlineExceeded when it did not take them within the send
  // timeout.
  absl::Status SendAll(const std::string& bytes);
  // Reads one line (without the trailing "\n" or "\r\n") before the deadline. DeadlineExceeded, Unavailable when
  // the peer closed the connection, ResourceExhausted when max_line_bytes arrived without a newline (the buffer
  // never grows beyond max_line_bytes + one 4 KiB read).
  absl::StatusOr<std::string> ReadLine(std::chrono::steady_clock::time_point deadline,
                                       size_t max_line_bytes = kMaxLineBytes);
  // Reads whatever arrives within `wait` (possibly nothing) and appends it to *out. Unavailable when the peer
  // closed the connection; ResourceExhausted once more than kMaxAvailableBytes came in this call (a flooding peer).
  absl::Status ReadAvailable(std::chrono::milliseconds wait, std::string* out);
  // Bytes read from the socket but not yet returned.
  size_t buffered_bytes() const { return buffer_.size(); }
  // Exactly n bytes before the deadline.
  absl::StatusOr<std::string> ReadExactly(size_t n, std::chrono::steady_clock::time_point deadline);

 private:
  int fd_ = -1;
  std::string buffer_;  // bytes read past the last line
};

class TcpListener {
 public:
  ~TcpListener();
  // Listens on bind_host:port (port 0 = any free port).
  static absl::StatusOr<std::unique_ptr<TcpListener>> Listen(const std::string& bind_host, int port);
  int port() const { return port_; }
  // Accepts one connection before the deadline (DeadlineExceeded otherwise); see TcpConnection::PeerAddress.
  absl::StatusOr<TcpConnection> Accept(std::chrono::steady_clock::time_point deadline);

 private:
  int fd_ = -1;
  int port_ = 0;
};

}  // namespace binpick::cell
