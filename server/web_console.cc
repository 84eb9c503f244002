#include "server/web_console.h"

#include <civetweb.h>

#include <algorithm>
#include <cstring>
#include <mutex>
#include <optional>
#include <vector>

#include <spdlog/spdlog.h>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "server/status_map.h"
#include "server/web_console_assets.h"

namespace binpick::server {
namespace {

constexpr char kCookieName[] = "binpick_token";
constexpr char kHtml[] = "text/html; charset=utf-8";
constexpr char kJson[] = "application/json";

// Sends one complete response (civetweb closes the connection after it: no keep-alive).
int Send(mg_connection* conn, int code, const char* content_type, const std::string& body,
         const std::string& extra_headers = "") {
  mg_printf(conn,
            "HTTP/1.1 %d %s\r\nContent-Type: %s\r\nContent-Length: %zu\r\nCache-Control: no-store\r\n"
            "X-Content-Type-Options: nosniff\r\nX-Frame-Options: DENY\r\nReferrer-Policy: no-referrer\r\n"
            "Content-Security-Policy: default-src 'self'; img-src 'self'; style-src 'self'; script-src 'self'\r\n"
            "Connection: close\r\n%s\r\n",
            code, mg_get_response_code_text(conn, code), content_type, body.size(), extra_headers.c_str());
  mg_write(conn, body.data(), body.size());
  return code;
}

int SendError(mg_connection* conn, int code, const std::string& message, bool html) {
  if (html) return Send(conn, code, kHtml, ErrorHtml(code, message));
  return Send(conn, code, kJson, nlohmann::json{{"error", message}, {"code", code}}.dump());
}

int HttpCode(absl::StatusCode code) {
  switch (code) {
    case absl::StatusCode::kUnauthenticated: return 401;
    case absl::StatusCode::kPermissionDenied: return 403;
    case absl::StatusCode::kNotFound: return 404;
    case absl::StatusCode::kInvalidArgument: return 400;
    case absl::StatusCode::kUnavailable:
    case absl::StatusCode::kResourceExhausted: return 503;
    default: return 500;
  }
}

// The value of `name` in a query string (URL-decoded), or nullopt.
std::optional<std::string> QueryVar(const char* query, const char* name) {
  if (query == nullptr) return std::nullopt;
  std::vector<char> buffer(std::strlen(query) + 1);
  const int n = mg_get_var(query, std::strlen(query), name, buffer.data(), buffer.size());
  if (n < 0) return std::nullopt;
  return std::string(buffer.data(), n);
}

std::string UrlEncode(const std::string& s) {
  std::vector<char> buffer(3 * s.size() + 1);
  mg_url_encode(s.c_str(), buffer.data(), buffer.size());
  return buffer.data();
}

// "Bearer <token>" from the Authorization header, else from the cookie; nullopt when neither is there.
std::optional<std::string> AuthorizationOf(mg_connection* conn) {
  if (const char* header = mg_get_header(conn, "Authorization"); header != nullptr) return std::string(header);
  const char* cookies = mg_get_header(conn, "Cookie");
  if (cookies == nullptr) return std::nullopt;
  std::vector<char> raw(std::strlen(cookies) + 1), decoded(std::strlen(cookies) + 1);
  if (mg_get_cookie(cookies, kCookieName, raw.data(), raw.size()) <= 0) return std::nullopt;
  mg_url_decode(raw.data(), static_cast<int>(std::strlen(raw.data())), decoded.data(),
                static_cast<int>(decoded.size()), 0);
  return absl::StrCat("Bearer ", decoded.data());
}

bool IsPagePath(const std::string& path) { return !absl::StartsWith(path, "/api/") && path != "/metrics"; }

}  // namespace

absl::StatusOr<std::unique_ptr<WebConsole>> WebConsole::Start(const WebConsoleOptions& options,
                                                              const Authenticator* auth, WebConsoleSources sources,
                                                              const MetricsRegistry* metrics) {
  static std::once_flag init;
  std::call_once(init, [] { mg_init_library(0); });
  std::unique_ptr<WebConsole> console(new WebConsole(auth, sources, metrics));
  const std::string threads = std::to_string(std::max(1, options.threads));
  const std::string timeout = std::to_string(options.request_timeout_ms);
  const std::string max_request = std::to_string(kMaxRequestBytes);
  const char* civet_options[] = {"listening_ports", options.listen.c_str(), "num_threads", threads.c_str(),
                                 "request_timeout_ms", timeout.c_str(), "max_request_size", max_request.c_str(),
                                 "enable_keep_alive", "no", "enable_directory_listing", "no", nullptr};
  mg_callbacks callbacks{};
  callbacks.log_message = [](const mg_connection*, const char* message) {
    spdlog::warn("http: {}", message);
    return 1;
  };
  console->context_ = mg_start(&callbacks, console.get(), civet_options);
  if (console->context_ == nullptr) {
    return absl::UnavailableError(absl::StrCat("--http-listen ", options.listen,
                                               ": cannot listen (address in use or invalid; host:port)"));
  }
  mg_set_request_handler(console->context_, "/", &WebConsole::HandleRequest, console.get());
  mg_server_port ports[4] = {};
  if (mg_get_server_ports(console->context_, 4, ports) > 0) console->port_ = ports[0].port;
  return console;
}

WebConsole::~WebConsole() {
  if (context_ != nullptr) mg_stop(context_);
}

int WebConsole::HandleRequest(mg_connection* conn, void* self) {
  try {
    return static_cast<const WebConsole*>(self)->Handle(conn);
  } catch (const std::exception& e) {
    spdlog::error("http: exception while serving a request: {}", e.what());
    return SendError(conn, 500, "internal error (see the server log)", false);
  }
}

int WebConsole::Handle(mg_connection* conn) const {
  const mg_request_info* request = mg_get_request_info(conn);
  const std::string path = request->local_uri != nullptr ? request->local_uri : "/";
  if (std::strcmp(request->request_method, "GET") != 0) {
    return Send(conn, 405, kJson, R"({"error":"read-only: GET only","code":405})", "Allow: GET\r\n");
  }
  if (path == "/assets/app.css") return Send(conn, 200, "text/css; charset=utf-8", kWebConsoleCss);
  if (path == "/assets/app.js") return Send(conn, 200, "text/javascript; charset=utf-8", kWebConsoleJs);
  if (path == "/logout") {
    return Send(conn, 200, kHtml, LoginHtml("Signed out."),
                absl::StrCat("Set-Cookie: ", kCookieName, "=; Max-Age=0; Path=/; HttpOnly; SameSite=Strict\r\n"));
  }
  if (std::optional<std::string> token = QueryVar(request->query_string, "token"); token.has_value()) {
    return RedirectWithCookie(conn, path == "/login" ? "/" : path, *token);
  }
  const std::optional<std::string> authorization = AuthorizationOf(conn);
  if (!authorization.has_value() && !auth_->accepts_everyone()) {
    if (IsPagePath(path)) {
      return Send(conn, 401, kHtml, LoginHtml(""), "WWW-Authenticate: Bearer realm=\"binpick\"\r\n");
    }
    return SendError(conn, 401, "send Authorization: Bearer <token>", false);
  }
  absl::StatusOr<Principal> who = auth_->AuthenticateHeader(authorization);
  if (!who.ok()) {
    if (IsPagePath(path)) return Send(conn, 401, kHtml, LoginHtml("That token is not valid."));
    return SendError(conn, 401, std::string(who.status().message()), false);
  }
  return HandleAuthenticated(conn, *who, path);
}

int WebConsole::RedirectWithCookie(mg_connection* conn, const std::string& path, const std::string& token) const {
  absl::StatusOr<Principal> who = auth_->AuthenticateHeader(absl::StrCat("Bearer ", token));
  if (!who.ok()) return Send(conn, 401, kHtml, LoginHtml("That token is not valid."));
  const std::string target = path == "/" && who->kind == Principal::Kind::kCell ? "/" + who->cell : path;
  return Send(conn, 303, kHtml, "",
              absl::StrCat("Location: ", target, "\r\nSet-Cookie: ", kCookieName, "=", UrlEncode(token),
                           "; Path=/; HttpOnly; SameSite=Strict\r\n"));
}

int WebConsole::HandleAuthenticated(mg_connection* conn, const Principal& who, const std::string& path) const {
  if (path == "/metrics") {
    if (metrics_ == nullptr) return SendError(conn, 404, "no metrics in this server", false);
    if (who.kind != Principal::Kind::kAdmin) return SendError(conn, 403, "/metrics needs the admin token", false);
    return Send(conn, 200, kPrometheusTextContentType, metrics_->Render());
  }
  if (path == "/" || path == "/login") return Send(conn, 200, kHtml, OverviewHtml());
  if (path == "/api/overview") {
    absl::StatusOr<nlohmann::json> overview = views_.Overview(who);
    if (!overview.ok()) return SendError(conn, HttpCode(overview.status().code()), overview.status().ToString(), false);
    return Send(conn, 200, kJson, overview->dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  }
  if (absl::StartsWith(path, "/cells/")) return HandleCellRoutes(conn, who, path.substr(7), false);
  if (absl::StartsWith(path, "/api/cells/")) return HandleCellRoutes(conn, who, path.substr(11), true);
  return SendError(conn, 404, "no such page: " + path, IsPagePath(path));
}

// "<id>" (the page or, with `api`, its JSON) or "<id>/picks/<n>.png" (a recorded picture).
int WebConsole::HandleCellRoutes(mg_connection* conn, const Principal& who, const std::string& rest, bool api) const {
  const size_t slash = rest.find('/');
  const std::string cell = "cells/" + rest.substr(0, slash);
  if (absl::Status s = RequireCell(who, cell); !s.ok()) return SendError(conn, 403, std::string(s.message()), !api);
  if (slash != std::string::npos) {
    const std::string tail = rest.substr(slash);
    uint64_t id = 0;
    if (api || !absl::StartsWith(tail, "/picks/") || !absl::EndsWith(tail, ".png") ||
        !absl::SimpleAtoi(tail.substr(7, tail.size() - 11), &id)) {
      return SendError(conn, 404, "no such page", !api);
    }
    std::optional<std::string> png = sources_.recorder->DebugPng(cell, id);
    if (!png) return SendError(conn, 404, "that pick is no longer recorded (the ring moved on)", false);
    return Send(conn, 200, "image/png", *png);
  }
  absl::StatusOr<nlohmann::json> view = views_.Cell(who, cell);
  if (!view.ok()) return SendError(conn, HttpCode(view.status().code()), std::string(view.status().message()), !api);
  if (!api) return Send(conn, 200, kHtml, CellHtml(cell));
  return Send(conn, 200, kJson, view->dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

}  // namespace binpick::server
