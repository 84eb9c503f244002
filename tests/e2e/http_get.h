#pragma once
// Test helper: one plain HTTP/1.1 request over a loopback TCP socket (no client library), the whole response read
// until the server closes the connection. Enough for binpickd's console, which answers with Connection: close.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

namespace binpick::testing {

struct HttpResponse {
  int status = 0;       // 0: no answer
  std::string headers;  // the status line and headers, as received
  std::string body;
  // The value of header `name` (case-sensitive as binpickd writes it), or "".
  std::string Header(const std::string& name) const {
    const size_t at = headers.find("\r\n" + name + ": ");
    if (at == std::string::npos) return "";
    const size_t start = at + name.size() + 4;
    return headers.substr(start, headers.find("\r\n", start) - start);
  }
};

// `extra_headers`: lines ending in "\r\n" ("Authorization: Bearer x\r\n").
inline HttpResponse HttpRequest(int port, const std::string& method, const std::string& target,
                                const std::string& extra_headers = "") {
  HttpResponse out;
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0) {
    close(fd);
    return out;
  }
  const std::string request = method + " " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n" +
                              extra_headers + (method == "POST" ? "Content-Length: 0\r\n" : "") + "\r\n";
  if (write(fd, request.data(), request.size()) != static_cast<ssize_t>(request.size())) {
    close(fd);
    return out;
  }
  std::string raw;
  char buffer[65536];
  for (ssize_t n; (n = read(fd, buffer, sizeof(buffer))) > 0;) raw.append(buffer, n);
  close(fd);
  const size_t split = raw.find("\r\n\r\n");
  if (raw.rfind("HTTP/1.", 0) != 0 || split == std::string::npos) return out;
  out.status = std::atoi(raw.c_str() + 9);
  out.headers = raw.substr(0, split + 2);
  out.body = raw.substr(split + 4);
  return out;
}

inline HttpResponse HttpGet(int port, const std::string& target, const std::string& token = "") {
  return HttpRequest(port, "GET", target, token.empty() ? "" : "Authorization: Bearer " + token + "\r\n");
}

}  // namespace binpick::testing
