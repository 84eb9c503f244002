#pragma once
// WebConsole: binpickd's read-only HTTP listener (--http-listen, off by default), on civetweb (Debian's
// libcivetweb): the live cell page (overview of cells, one page per cell, its recorded debug pictures), the JSON
// those pages fetch every few seconds, and /metrics in the Prometheus text format.
// Same tokens as the API: "Authorization: Bearer <token>", or once "?token=<token>" (or the login form, a GET),
// which sets an HttpOnly, SameSite=Strict cookie and redirects to the page without the token in its address.
// No token: 401; a cell token opening another cell: 403; /metrics: admin only (its labels name every cell).
// GET only (anything else 405). Bounded: a few worker threads of its own (never gRPC's), request headers at most
// kMaxRequestBytes, a request timeout. Thread-safe; start once, stopped by the destructor.

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "server/auth.h"
#include "server/web_console_views.h"

struct mg_context;
struct mg_connection;

namespace binpick::server {

struct WebConsoleOptions {
  std::string listen = "127.0.0.1:8080";  // host:port; port 0 = any free port (see WebConsole::port)
  int threads = 4;                        // civetweb worker threads (each serves one connection at a time)
  int request_timeout_ms = 10000;
};

class WebConsole {
 public:
  static constexpr int kMaxRequestBytes = 16 * 1024;  // request line + headers

  // Starts listening; the error names the address when it cannot be bound. Everything is borrowed for the
  // console's lifetime (`metrics` in `sources` may be null: /metrics is then 404).
  static absl::StatusOr<std::unique_ptr<WebConsole>> Start(const WebConsoleOptions& options,
                                                           const Authenticator* auth, WebConsoleSources sources,
                                                           const MetricsRegistry* metrics);
  ~WebConsole();
  WebConsole(const WebConsole&) = delete;
  WebConsole& operator=(const WebConsole&) = delete;

  // The bound TCP port.
  int port() const { return port_; }

 private:
  WebConsole(const Authenticator* auth, WebConsoleSources sources, const MetricsRegistry* metrics)
      : auth_(auth), views_(sources), sources_(sources), metrics_(metrics) {}
  static int HandleRequest(mg_connection* conn, void* self);
  int Handle(mg_connection* conn) const;
  int HandleAuthenticated(mg_connection* conn, const Principal& who, const std::string& path) const;
  int HandleCellRoutes(mg_connection* conn, const Principal& who, const std::string& rest, bool api) const;
  int RedirectWithCookie(mg_connection* conn, const std::string& path, const std::string& token) const;

  const Authenticator* auth_;
  WebConsoleViews views_;
  WebConsoleSources sources_;
  const MetricsRegistry* metrics_;
  mg_context* context_ = nullptr;
  int port_ = 0;
};

}  // namespace binpick::server
