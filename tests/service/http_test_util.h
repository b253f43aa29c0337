// Raw HTTP/1.1 over loopback TCP for the dashboard tests: every byte of the request is the
// test's (forged Host, Origin, missing headers, slow heads), and the reply is read until the
// server closes the connection (the dashboard answers with Connection: close).
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

namespace p2cws::testing {

struct HttpReply {
  int status = -1;  // -1: no reply (refused, closed, timed out)
  std::string head, body;
  double seconds = 0;  // connect to the end of the reply
  bool Has(const std::string& s) const {
    return head.find(s) != std::string::npos || body.find(s) != std::string::npos;
  }
};

inline int ConnectLoopback(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// Reads until EOF or `timeout_s`; parses the status line.
inline HttpReply ReadReply(int fd, double timeout_s, std::chrono::steady_clock::time_point t0) {
  HttpReply r;
  std::string all;
  char buf[8192];
  const auto end = t0 + std::chrono::duration<double>(timeout_s);
  while (true) {
    const int ms = static_cast<int>(
        std::chrono::duration<double, std::milli>(end - std::chrono::steady_clock::now()).count());
    if (ms <= 0) break;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, ms) <= 0) break;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    all.append(buf, static_cast<size_t>(n));
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const size_t blank = all.find("\r\n\r\n");
  if (all.rfind("HTTP/1.", 0) == 0 && all.size() > 12) {
    r.status = std::atoi(all.c_str() + 9);
    r.head = all.substr(0, blank);
    r.body = blank == std::string::npos ? "" : all.substr(blank + 4);
  }
  return r;
}

inline HttpReply RawHttp(int port, const std::string& request, double timeout_s = 5) {
  const auto t0 = std::chrono::steady_clock::now();
  const int fd = ConnectLoopback(port);
  if (fd < 0) return {};
  size_t sent = 0;
  while (sent < request.size()) {
    const ssize_t n = ::send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += static_cast<size_t>(n);
  }
  HttpReply r = ReadReply(fd, timeout_s, t0);
  ::close(fd);
  return r;
}

// A request: `host` "" sends no Host header; headers are "Name: value" lines.
inline std::string HttpRequest(const std::string& method, const std::string& target,
                               const std::string& host,
                               const std::vector<std::string>& headers = {},
                               const std::string& body = "") {
  std::string r = method + " " + target + " HTTP/1.1\r\n";
  if (!host.empty()) r += "Host: " + host + "\r\n";
  for (const auto& h : headers) r += h + "\r\n";
  if (!body.empty() || method == "POST")
    r += "Content-Length: " + std::to_string(body.size()) + "\r\n";
  return r + "\r\n" + body;
}

// A client that sends its request head one header line at a time (slowloris).
class SlowClient {
 public:
  explicit SlowClient(int port) : fd_(ConnectLoopback(port)) {
    Send("GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n");
  }
  ~SlowClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  SlowClient(const SlowClient&) = delete;
  SlowClient& operator=(const SlowClient&) = delete;
  bool Connected() const { return fd_ >= 0; }
  // One more header line; false when the server has closed the connection.
  bool Tick() { return Send("X-Slow-" + std::to_string(++n_) + ": still typing\r\n"); }
  // What the server sent before closing (a 408), or "" while it keeps the connection open.
  std::string ClosedWith() {
    std::string got;
    char buf[1024];
    while (true) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 0) <= 0) return closed_ ? got : "";
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) {
        closed_ = true;
        return got.empty() ? "(closed)" : got;
      }
      got.append(buf, static_cast<size_t>(n));
    }
  }

 private:
  bool Send(const std::string& s) {
    return fd_ >= 0 &&
           ::send(fd_, s.data(), s.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(s.size());
  }
  int fd_;
  int n_ = 0;
  bool closed_ = false;
};

// A free loopback TCP port (bound, read back, released).
inline int FreeTcpPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  (void)::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  ::close(fd);
  return ntohs(a.sin_port);
}

// A JSON array nested `depth` levels deep: [[[...]]] (the body that crashed the editor).
inline std::string DeepArray(int depth) {
  return std::string(static_cast<size_t>(depth), '[') +
         std::string(static_cast<size_t>(depth), ']');
}

}  // namespace p2cws::testing
