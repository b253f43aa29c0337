#include "v2x/udp.h"

#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/error.h"

namespace p2cws::v2x {

namespace {

addrinfo* Resolve(const std::string& host, uint16_t port, bool passive, const char* what) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = passive ? AI_PASSIVE : 0;
  addrinfo* res = nullptr;
  const std::string service = std::to_string(port);
  const int rc = getaddrinfo(host.empty() ? nullptr : host.c_str(), service.c_str(), &hints, &res);
  if (rc != 0 || !res) {
    throw core::Error(std::string(what) + ": cannot resolve '" + host + ":" + service +
                      "': " + gai_strerror(rc));
  }
  return res;
}

}  // namespace

UdpSender::UdpSender(const std::string& host, uint16_t port) {
  addrinfo* res = Resolve(host, port, false, "V2X UDP forward address");
  fd_ = socket(res->ai_family, res->ai_socktype, res->ai_protocol);
  if (fd_ < 0) {
    freeaddrinfo(res);
    throw core::Error("V2X UDP: socket(): " + std::string(std::strerror(errno)));
  }
  const auto* p = reinterpret_cast<const uint8_t*>(res->ai_addr);
  addr_.assign(p, p + res->ai_addrlen);
  freeaddrinfo(res);
}

UdpSender::~UdpSender() {
  if (fd_ >= 0) close(fd_);
}

bool UdpSender::Send(const std::vector<uint8_t>& datagram) {
  const ssize_t n =
      sendto(fd_, datagram.data(), datagram.size(), MSG_DONTWAIT,
             reinterpret_cast<const sockaddr*>(addr_.data()), static_cast<socklen_t>(addr_.size()));
  if (n == static_cast<ssize_t>(datagram.size())) {
    ++sent_;
    return true;
  }
  ++failed_;
  return false;
}

UdpReceiver::UdpReceiver(const std::string& bind_host, uint16_t port, size_t max_bytes)
    : max_bytes_(max_bytes), buf_(max_bytes + 1) {
  addrinfo* res = Resolve(bind_host, port, true, "V2X UDP listen address");
  fd_ = socket(res->ai_family, res->ai_socktype, res->ai_protocol);
  if (fd_ < 0) {
    freeaddrinfo(res);
    throw core::Error("V2X UDP: socket(): " + std::string(std::strerror(errno)));
  }
  const int one = 1;
  setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (bind(fd_, res->ai_addr, res->ai_addrlen) != 0) {
    const std::string err = std::strerror(errno);
    freeaddrinfo(res);
    close(fd_);
    fd_ = -1;
    throw core::Error("V2X UDP: cannot bind " + bind_host + ":" + std::to_string(port) + ": " +
                      err);
  }
  freeaddrinfo(res);
  sockaddr_storage ss{};
  socklen_t len = sizeof ss;
  if (getsockname(fd_, reinterpret_cast<sockaddr*>(&ss), &len) == 0) {
    if (ss.ss_family == AF_INET) {
      port_ = ntohs(reinterpret_cast<sockaddr_in*>(&ss)->sin_port);
    } else if (ss.ss_family == AF_INET6) {
      port_ = ntohs(reinterpret_cast<sockaddr_in6*>(&ss)->sin6_port);
    }
  }
}

UdpReceiver::~UdpReceiver() {
  if (fd_ >= 0) close(fd_);
}

std::optional<ReceivedDatagram> UdpReceiver::Receive(int timeout_ms) {
  pollfd pfd{fd_, POLLIN, 0};
  const int rc = poll(&pfd, 1, timeout_ms);
  if (rc <= 0 || !(pfd.revents & POLLIN)) return std::nullopt;
  const ssize_t n = recv(fd_, buf_.data(), buf_.size(), MSG_DONTWAIT | MSG_TRUNC);
  if (n < 0) return std::nullopt;
  ReceivedDatagram d;
  d.truncated = static_cast<size_t>(n) > max_bytes_;
  const size_t kept = std::min(static_cast<size_t>(n), max_bytes_);
  d.bytes.assign(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(kept));
  return d;
}

}  // namespace p2cws::v2x
