#include "clients/cell/tcp_connection.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <sys/time.h>

#include <cerrno>
#include <cstring>

#include "absl/strings/str_cat.h"

namespace binpick::cell {
namespace {

int MillisUntil(std::chrono::steady_clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
  return left.count() < 0 ? 0 : static_cast<int>(std::min<long long>(left.count(), 1 << 30));
}

}  // namespace

TcpConnection::~TcpConnection() { Close(); }

TcpConnection::TcpConnection(TcpConnection&& other) noexcept : fd_(other.fd_), buffer_(std::move(other.buffer_)) {
  other.fd_ = -1;
}

TcpConnection& TcpConnection::operator=(TcpConnection&& other) noexcept {
  if (this != &other) {
    Close();
    fd_ = other.fd_;
    buffer_ = std::move(other.buffer_);
    other.fd_ = -1;
  }
  return *this;
}

void TcpConnection::ConfigureSocket(std::chrono::milliseconds send_timeout) {
  if (fd_ < 0) return;
  const int one = 1, idle_s = 5, interval_s = 2, probes = 3;
  setsockopt(fd_, SOL_SOCKET, SO_KEEPALIVE, &one, sizeof(one));
  setsockopt(fd_, IPPROTO_TCP, TCP_KEEPIDLE, &idle_s, sizeof(idle_s));
  setsockopt(fd_, IPPROTO_TCP, TCP_KEEPINTVL, &interval_s, sizeof(interval_s));
  setsockopt(fd_, IPPROTO_TCP, TCP_KEEPCNT, &probes, sizeof(probes));
  timeval tv{};
  tv.tv_sec = static_cast<time_t>(send_timeout.count() / 1000);
  tv.tv_usec = static_cast<suseconds_t>((send_timeout.count() % 1000) * 1000);
  setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
}

std::string TcpConnection::PeerAddress() const {
  if (fd_ < 0) return "";
  sockaddr_storage addr{};
  socklen_t len = sizeof(addr);
  if (getpeername(fd_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) return "";
  char text[INET6_ADDRSTRLEN] = {0};
  const void* ip = addr.ss_family == AF_INET
                       ? static_cast<const void*>(&reinterpret_cast<sockaddr_in*>(&addr)->sin_addr)
                       : static_cast<const void*>(&reinterpret_cast<sockaddr_in6*>(&addr)->sin6_addr);
  if (inet_ntop(addr.ss_family, ip, text, sizeof(text)) == nullptr) return "";
  return text;
}

void TcpConnection::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  buffer_.clear();
}

absl::StatusOr<TcpConnection> TcpConnection::Connect(const std::string& host, int port,
                                                     std::chrono::milliseconds timeout,
                                                     const AddressResolver& resolver) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  absl::StatusOr<AddressList> addresses = ResolveBounded(host, port, deadline, resolver);
  if (!addresses.ok()) return addresses.status();
  std::string last_error = "no address";
  for (addrinfo* ai = addresses->get(); ai != nullptr; ai = ai->ai_next) {
    const int fd = ::socket(ai->ai_family, ai->ai_socktype | SOCK_CLOEXEC, ai->ai_protocol);
    if (fd < 0) continue;
    const int flags = fcntl(fd, F_GETFL, 0);
    fcntl(fd, F_SETFL, flags | O_NONBLOCK);
    int r = ::connect(fd, ai->ai_addr, ai->ai_addrlen);
    if (r < 0 && errno == EINPROGRESS) {
      pollfd p{fd, POLLOUT, 0};
      r = ::poll(&p, 1, MillisUntil(deadline));
      if (r == 1) {
        int err = 0;
        socklen_t len = sizeof(err);
        getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
        r = err == 0 ? 0 : -1;
        errno = err;
      } else {
        if (r == 0) errno = ETIMEDOUT;
        r = -1;
      }
    }
    if (r == 0) {
      fcntl(fd, F_SETFL, flags);
      const int one = 1;
      setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
      TcpConnection connection(fd);
      connection.ConfigureSocket();
      return connection;
    }
    last_error = std::strerror(errno);
    ::close(fd);
  }
  return absl::UnavailableError(absl::StrCat("cannot connect to ", host, ":", port, ": ", last_error));
}

absl::Status TcpConnection::SendAll(const std::string& bytes) {
  if (fd_ < 0) return absl::UnavailableError("connection is closed");
  size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      return absl::DeadlineExceededError(absl::StrCat("the peer took no data within the send timeout (", sent, " of ",
                                                      bytes.size(), " bytes sent)"));
    }
    if (n <= 0) return absl::UnavailableError(absl::StrCat("connection lost while sending: ", std::strerror(errno)));
    sent += static_cast<size_t>(n);
  }
  return absl::OkStatus();
}

absl::Status TcpConnection::ReadAvailable(std::chrono::milliseconds wait, std::string* out) {
  if (fd_ < 0) return absl::UnavailableError("connection is closed");
  out->append(buffer_);
  buffer_.clear();
  const auto deadline = std::chrono::steady_clock::now() + wait;
  bool first = true;
  size_t received = 0;
  while (true) {
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, first ? MillisUntil(deadline) : 0);
    first = false;
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return absl::OkStatus();
    char chunk[4096];
    const ssize_t n = ::recv(fd_, chunk, sizeof(chunk), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n == 0) return absl::UnavailableError("the robot closed the connection");
    if (n < 0) return absl::UnavailableError(absl::StrCat("connection lost: ", std::strerror(errno)));
    out->append(chunk, static_cast<size_t>(n));
    received += static_cast<size_t>(n);
    if (received > kMaxAvailableBytes) {
      return absl::ResourceExhaustedError(absl::StrCat("the peer sent more than ", kMaxAvailableBytes,
                                                       " bytes unasked: flooding"));
    }
  }
}

absl::StatusOr<std::string> TcpConnection::ReadLine(std::chrono::steady_clock::time_point deadline,
                                                    size_t max_line_bytes) {
  if (fd_ < 0) return absl::UnavailableError("connection is closed");
  while (true) {
    const size_t nl = buffer_.find('\n');
    if (nl != std::string::npos && nl <= max_line_bytes) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return line;
    }
    if (buffer_.size() > max_line_bytes) {
      buffer_.clear();
      return absl::ResourceExhaustedError(
          absl::StrCat("the peer sent more than ", max_line_bytes, " bytes without a newline"));
    }
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, MillisUntil(deadline));
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) return absl::DeadlineExceededError("no answer line in time");
    char chunk[4096];
    const ssize_t n = ::recv(fd_, chunk, sizeof(chunk), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n == 0) return absl::UnavailableError("the peer closed the connection");
    if (n < 0) return absl::UnavailableError(absl::StrCat("connection lost: ", std::strerror(errno)));
    buffer_.append(chunk, static_cast<size_t>(n));
  }
}

absl::StatusOr<std::string> TcpConnection::ReadExactly(size_t n, std::chrono::steady_clock::time_point deadline) {
  while (buffer_.size() < n) {
    if (fd_ < 0) return absl::UnavailableError("connection is closed");
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, MillisUntil(deadline));
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) return absl::DeadlineExceededError("not enough bytes in time");
    char chunk[4096];
    const ssize_t got = ::recv(fd_, chunk, sizeof(chunk), 0);
    if (got < 0 && errno == EINTR) continue;
    if (got == 0) return absl::UnavailableError("the peer closed the connection");
    if (got < 0) return absl::UnavailableError(absl::StrCat("connection lost: ", std::strerror(errno)));
    buffer_.append(chunk, static_cast<size_t>(got));
  }
  std::string out = buffer_.substr(0, n);
  buffer_.erase(0, n);
  return out;
}

TcpListener::~TcpListener() {
  if (fd_ >= 0) ::close(fd_);
}

absl::StatusOr<std::unique_ptr<TcpListener>> TcpListener::Listen(const std::string& bind_host, int port) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  if (inet_pton(AF_INET, bind_host.c_str(), &addr.sin_addr) != 1) {
    return absl::InvalidArgumentError("listen address must be a numeric IPv4 address: " + bind_host);
  }
  // NOLINTNEXTLINE(modernize-make-unique): the constructor is private
  auto l = std::unique_ptr<TcpListener>(new TcpListener());
  l->fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (l->fd_ < 0) return absl::UnavailableError(std::strerror(errno));
  const int one = 1;
  setsockopt(l->fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  if (::bind(l->fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 || ::listen(l->fd_, 8) != 0) {
    return absl::UnavailableError(absl::StrCat("cannot listen on ", bind_host, ":", port, ": ", std::strerror(errno)));
  }
  socklen_t len = sizeof(addr);
  getsockname(l->fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  l->port_ = ntohs(addr.sin_port);
  return l;
}

absl::StatusOr<TcpConnection> TcpListener::Accept(std::chrono::steady_clock::time_point deadline) {
  while (true) {
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, MillisUntil(deadline));
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) return absl::DeadlineExceededError("nobody connected in time");
    const int fd = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0 && (errno == EINTR || errno == ECONNABORTED)) continue;
    if (fd < 0) return absl::UnavailableError(std::strerror(errno));
    TcpConnection connection(fd);
    connection.ConfigureSocket();
    return connection;
  }
}

}  // namespace binpick::cell
