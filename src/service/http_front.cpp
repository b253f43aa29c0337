#include "service/http_front.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <list>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "core/error.h"
#include "core/log_throttle.h"
#include "service/http_router.h"

namespace p2cws::service {
namespace {

int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

int64_t Ms(double s) { return static_cast<int64_t>(s * 1000.0); }

core::LogThrottle& Throttle() {
  static core::LogThrottle t(3, 60);
  return t;
}

std::string PeerAddress(int fd, int* port) {
  sockaddr_storage a{};
  socklen_t n = sizeof a;
  char buf[INET6_ADDRSTRLEN] = "?";
  *port = 0;
  if (getpeername(fd, reinterpret_cast<sockaddr*>(&a), &n) == 0) {
    if (a.ss_family == AF_INET) {
      const auto* v4 = reinterpret_cast<const sockaddr_in*>(&a);
      inet_ntop(AF_INET, &v4->sin_addr, buf, sizeof buf);
      *port = ntohs(v4->sin_port);
    } else if (a.ss_family == AF_INET6) {
      const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&a);
      inet_ntop(AF_INET6, &v6->sin6_addr, buf, sizeof buf);
      *port = ntohs(v6->sin6_port);
    }
  }
  return buf;
}

// Best effort, never blocking: a short error response to a client the gate gives up on.
void SendAndClose(int fd, int status, const char* reason) {
  const std::string body = std::string("{\"error\":\"") + reason + "\"}";
  const std::string msg =
      "HTTP/1.1 " + std::to_string(status) + " " + reason +
      "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
      "\r\nConnection: close\r\n\r\n" + body;
  (void)!::send(fd, msg.data(), msg.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  ::shutdown(fd, SHUT_WR);
  ::close(fd);
}

// A connection from its accept to its close.
struct Conn {
  int fd = -1;
  std::string client;  // peer address, without the port
  std::string buf;     // what the gate read: the head, and a small body
  int64_t accepted_ms = 0;
  size_t head_end = 0;  // head length including the blank line; 0 while incomplete
  size_t need = 0;      // bytes the gate waits for once the head is complete
  bool stream = false;  // GET /stream.mjpg: no response deadline
};

// The value of header `name` (lower case) in a complete head, or "" (RFC 9110 §5.1:
// field names are case-insensitive).
std::string HeaderValue(const std::string& head, const std::string& name) {
  size_t at = head.find("\r\n");
  while (at != std::string::npos && at + 2 < head.size()) {
    const size_t start = at + 2, end = head.find("\r\n", start);
    if (end == std::string::npos || end == start) break;
    const size_t colon = head.find(':', start);
    if (colon != std::string::npos && colon < end && colon - start == name.size()) {
      bool same = true;
      for (size_t i = 0; i < name.size() && same; ++i)
        same = std::tolower(static_cast<unsigned char>(head[start + i])) == name[i];
      if (same) {
        const size_t v = head.find_first_not_of(" \t", colon + 1);
        return v < end ? head.substr(v, head.find_last_not_of(" \t", end - 1) + 1 - v) : "";
      }
    }
    at = end;
  }
  return "";
}

// Once the head is complete: how much the gate reads before a worker takes over.
void PlanBody(Conn* c, size_t gate_body_bytes) {
  const std::string head = c->buf.substr(0, c->head_end);
  c->stream = head.rfind("GET /stream.mjpg", 0) == 0;
  c->need = c->head_end;
  // A client that asks for 100 Continue waits for it: httplib sends it (RFC 9110 §10.1.1).
  if (!HeaderValue(head, "expect").empty() || !HeaderValue(head, "transfer-encoding").empty()) {
    return;
  }
  const std::string cl = HeaderValue(head, "content-length");
  if (cl.empty() || cl.size() > 12 || cl.find_first_not_of("0123456789") != std::string::npos) {
    return;  // none, or malformed: httplib answers it
  }
  const size_t length = std::stoull(cl);
  if (length <= gate_body_bytes) c->need = c->head_end + length;
}

// httplib::Stream over a connection: first the bytes the gate read, then the socket, each wait
// bounded by the I/O timeout and by the request's read deadline / the response's write deadline.
class GateStream final : public httplib::Stream {
 public:
  GateStream(Conn&& c, const HttpLimits& l)
      : c_(std::move(c)),
        io_ms_(Ms(l.io_timeout_s)),
        read_deadline_ms_(c_.accepted_ms + Ms(l.request_timeout_s)),
        write_deadline_ms_(c_.stream ? INT64_MAX : NowMs() + Ms(l.response_timeout_s)) {}
  bool is_readable() const override { return off_ < c_.buf.size() || Wait(POLLIN); }
  bool is_writable() const override { return Wait(POLLOUT); }
  ssize_t read(char* ptr, size_t size) override {
    if (off_ < c_.buf.size()) {
      const size_t n = std::min(size, c_.buf.size() - off_);
      std::memcpy(ptr, c_.buf.data() + off_, n);
      off_ += n;
      return static_cast<ssize_t>(n);
    }
    while (Wait(POLLIN)) {
      const ssize_t n = ::recv(c_.fd, ptr, size, 0);
      if (n >= 0) return n;
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return -1;
    }
    return -1;
  }
  ssize_t write(const char* ptr, size_t size) override {
    size_t done = 0;
    while (done < size) {
      const ssize_t n = ::send(c_.fd, ptr + done, size - done, MSG_NOSIGNAL);
      if (n > 0) {
        done += static_cast<size_t>(n);
      } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
        if (!Wait(POLLOUT)) return -1;
      } else {
        return -1;
      }
    }
    return static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = PeerAddress(c_.fd, &port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage a{};
    socklen_t n = sizeof a;
    char host[NI_MAXHOST] = "", serv[NI_MAXSERV] = "";
    port = 0;
    if (getsockname(c_.fd, reinterpret_cast<sockaddr*>(&a), &n) == 0 &&
        getnameinfo(reinterpret_cast<sockaddr*>(&a), n, host, sizeof host, serv, sizeof serv,
                    NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
      port = std::atoi(serv);
    }
    ip = host;
  }
  socket_t socket() const override { return c_.fd; }
  const Conn& conn() const { return c_; }

 private:
  bool Wait(short events) const {
    const int64_t deadline = events == POLLIN ? read_deadline_ms_ : write_deadline_ms_;
    const int64_t ms = std::min(io_ms_, deadline - NowMs());
    if (ms <= 0) return false;
    pollfd p{c_.fd, events, 0};
    int rc;
    do {
      rc = ::poll(&p, 1, static_cast<int>(ms));
    } while (rc < 0 && errno == EINTR);
    return rc > 0 && (p.revents & (events | POLLHUP | POLLERR)) != 0;
  }
  Conn c_;
  size_t off_ = 0;
  int64_t io_ms_, read_deadline_ms_, write_deadline_ms_;
};

int Listen(const std::string& bind, int port) {
  addrinfo hints{}, *res = nullptr;
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  const std::string service = std::to_string(port);
  if (getaddrinfo(bind.c_str(), service.c_str(), &hints, &res) != 0) return -1;
  int fd = -1;
  for (addrinfo* a = res; a != nullptr && fd < 0; a = a->ai_next) {
    fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC | SOCK_NONBLOCK, a->ai_protocol);
    if (fd < 0) continue;
    const int yes = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    if (::bind(fd, a->ai_addr, a->ai_addrlen) != 0 || ::listen(fd, 128) != 0) {
      ::close(fd);
      fd = -1;
    }
  }
  freeaddrinfo(res);
  return fd;
}

}  // namespace

struct HttpFront::Impl {
  HttpLimits limits;
  HttpRouter* router = nullptr;
  int listen_fd = -1, port = 0;
  int wake[2] = {-1, -1};
  int busy_cap = 2;
  std::atomic<bool> stopping{false};
  std::thread gate;
  std::vector<std::thread> workers;
  std::list<Conn> waiting;  // gate thread only, oldest first

  std::mutex mu;  // guards what follows
  std::condition_variable cv;
  std::deque<Conn> ready;
  std::map<std::string, int> open_by_client;  // waiting + ready + answered
  std::map<std::string, int> busy_by_client;

  std::atomic<int64_t> accepted{0}, served{0}, header_timeouts{0}, body_timeouts{0}, too_large{0},
      evicted{0}, refused{0}, closed_early{0};

  void GateLoop();
  void AcceptAll();
  bool Admit(const std::string& client);
  void CloseWaiting(std::list<Conn>::iterator it, int status, const char* reason);
  // Reads what is there; true when the connection left `waiting` (ready or closed).
  bool ReadSome(std::list<Conn>::iterator it);
  void Expire(int64_t now_ms);
  void Dispatch(std::list<Conn>::iterator it);
  void WorkerLoop();
  void Forget(const std::string& client, bool busy);
};

void HttpFront::Impl::Forget(const std::string& client, bool busy) {
  std::lock_guard<std::mutex> lock(mu);
  if (--open_by_client[client] <= 0) open_by_client.erase(client);
  if (busy && --busy_by_client[client] <= 0) busy_by_client.erase(client);
  cv.notify_all();
}

void HttpFront::Impl::CloseWaiting(std::list<Conn>::iterator it, int status, const char* reason) {
  if (status > 0) {
    SendAndClose(it->fd, status, reason);
  } else {
    ::close(it->fd);
  }
  Forget(it->client, false);
  waiting.erase(it);
}

// Room for one more connection from `client`: closes the oldest waiting one (that client's
// when it is at its cap, anyone's when all slots are taken). False: refuse the new one.
bool HttpFront::Impl::Admit(const std::string& client) {
  int open;
  {
    std::lock_guard<std::mutex> lock(mu);
    open = open_by_client.count(client) ? open_by_client[client] : 0;
  }
  auto evict = [&](bool same_client) {
    for (auto it = waiting.begin(); it != waiting.end(); ++it) {
      if (same_client && it->client != client) continue;
      ++evicted;
      if (auto n = Throttle().Allow("http-evict"); n >= 0) {
        spdlog::warn("dashboard: closed a waiting connection from {} to admit a newer one{}",
                     it->client, core::Suppressed(n));
      }
      CloseWaiting(it, 0, "");
      return true;
    }
    return false;
  };
  if (open >= limits.max_connections_per_client && !evict(true)) return false;
  if (static_cast<int>(waiting.size()) >= limits.max_connections) evict(false);
  return true;
}

void HttpFront::Impl::AcceptAll() {
  while (true) {
    const int fd = ::accept4(listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EMFILE || errno == ENFILE) {
        ++refused;
        if (auto n = Throttle().Allow("http-emfile"); n >= 0) {
          spdlog::warn("dashboard: out of file descriptors; closing a waiting connection{}",
                       core::Suppressed(n));
        }
        if (!waiting.empty()) {
          CloseWaiting(waiting.begin(), 0, "");
        } else {
          std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
      }
      return;  // EAGAIN: all taken; anything else: try again on the next poll
    }
    ++accepted;
    const int yes = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
    int peer_port;
    Conn c;
    c.fd = fd;
    c.client = PeerAddress(fd, &peer_port);
    c.accepted_ms = NowMs();
    if (!Admit(c.client)) {
      ++refused;
      if (auto n = Throttle().Allow("http-refuse"); n >= 0) {
        spdlog::warn("dashboard: refused a connection from {}: {} open connections{}", c.client,
                     limits.max_connections_per_client, core::Suppressed(n));
      }
      SendAndClose(fd, 503, "Service Unavailable");
      continue;
    }
    {
      std::lock_guard<std::mutex> lock(mu);
      ++open_by_client[c.client];
    }
    waiting.push_back(std::move(c));
    ReadSome(std::prev(waiting.end()));  // the request is often there already
  }
}

bool HttpFront::Impl::ReadSome(std::list<Conn>::iterator it) {
  Conn& c = *it;
  char chunk[4096];
  while (true) {
    const size_t cap = c.head_end ? c.need : limits.max_header_bytes + 1;
    if (c.buf.size() >= cap) break;
    const ssize_t n = ::recv(c.fd, chunk, std::min(sizeof chunk, cap - c.buf.size()), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
    if (n <= 0) {  // the client went away (or half-closed) before its request was complete
      if (c.head_end && c.buf.size() >= c.need) break;
      ++closed_early;
      CloseWaiting(it, 0, "");
      return true;
    }
    const size_t before = c.buf.size();
    c.buf.append(chunk, static_cast<size_t>(n));
    if (!c.head_end) {
      const size_t at = c.buf.find("\r\n\r\n", before >= 3 ? before - 3 : 0);
      if (at != std::string::npos) {
        c.head_end = at + 4;
        PlanBody(&c, limits.gate_body_bytes);
      }
    }
  }
  if (!c.head_end && c.buf.size() > limits.max_header_bytes) {
    ++too_large;
    if (auto n = Throttle().Allow("http-431"); n >= 0) {
      spdlog::warn("dashboard: request head from {} over {} bytes: 431{}", c.client,
                   limits.max_header_bytes, core::Suppressed(n));
    }
    CloseWaiting(it, 431, "Request Header Fields Too Large");
    return true;
  }
  if (c.head_end && c.buf.size() >= c.need) {
    Dispatch(it);
    return true;
  }
  return false;
}

void HttpFront::Impl::Dispatch(std::list<Conn>::iterator it) {
  std::unique_lock<std::mutex> lock(mu);
  if (ready.size() >= limits.max_queued) {
    lock.unlock();
    ++refused;
    CloseWaiting(it, 503, "Service Unavailable");
    return;
  }
  ready.push_back(std::move(*it));
  lock.unlock();
  cv.notify_one();
  waiting.erase(it);
}

void HttpFront::Impl::Expire(int64_t now_ms) {
  for (auto it = waiting.begin(); it != waiting.end();) {
    const auto next = std::next(it);
    const bool head = it->head_end == 0;
    const int64_t deadline =
        it->accepted_ms + Ms(head ? limits.header_timeout_s : limits.request_timeout_s);
    if (now_ms >= deadline) {
      ++(head ? header_timeouts : body_timeouts);
      if (auto n = Throttle().Allow("http-408"); n >= 0) {
        spdlog::warn("dashboard: closed a connection from {}: request {} not complete after {} s{}",
                     it->client, head ? "head" : "body",
                     head ? limits.header_timeout_s : limits.request_timeout_s,
                     core::Suppressed(n));
      }
      CloseWaiting(it, 408, "Request Timeout");
    }
    it = next;
  }
}

void HttpFront::Impl::GateLoop() {
  std::vector<pollfd> fds;
  std::vector<std::list<Conn>::iterator> conns;
  while (!stopping) {
    fds.clear();
    conns.clear();
    fds.push_back({wake[0], POLLIN, 0});
    fds.push_back({listen_fd, POLLIN, 0});
    int64_t next_ms = NowMs() + 1000;
    for (auto it = waiting.begin(); it != waiting.end(); ++it) {
      fds.push_back({it->fd, POLLIN, 0});
      conns.push_back(it);
      const double t = it->head_end ? limits.request_timeout_s : limits.header_timeout_s;
      next_ms = std::min(next_ms, it->accepted_ms + Ms(t));
    }
    const int timeout = static_cast<int>(std::max<int64_t>(0, next_ms - NowMs()));
    if (::poll(fds.data(), fds.size(), timeout) < 0 && errno != EINTR) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      continue;
    }
    if (fds[0].revents) {
      char drain[64];
      while (::read(wake[0], drain, sizeof drain) > 0) {
      }
    }
    for (size_t i = 0; i < conns.size(); ++i) {
      if (fds[i + 2].revents) ReadSome(conns[i]);
    }
    if (fds[1].revents & POLLIN) AcceptAll();
    Expire(NowMs());
  }
}

void HttpFront::Impl::WorkerLoop() {
  while (true) {
    std::unique_lock<std::mutex> lock(mu);
    std::deque<Conn>::iterator pick;
    cv.wait(lock, [&] {
      if (stopping) return true;
      pick = std::find_if(ready.begin(), ready.end(), [&](const Conn& c) {
        const auto b = busy_by_client.find(c.client);
        return b == busy_by_client.end() || b->second < busy_cap;
      });
      return pick != ready.end();
    });
    if (stopping) return;
    Conn c = std::move(*pick);
    ready.erase(pick);
    ++busy_by_client[c.client];
    lock.unlock();
    const std::string client = c.client;
    const int fd = c.fd;
    if (NowMs() > c.accepted_ms + Ms(limits.request_timeout_s)) {  // waited too long for us
      ++refused;
      SendAndClose(fd, 503, "Service Unavailable");
    } else {
      ++served;
      GateStream stream(std::move(c), limits);
      try {
        router->ServeOne(stream);
      } catch (const std::exception& e) {  // httplib catches handler exceptions; belt and braces
        spdlog::warn("dashboard: request failed: {}", e.what());
      }
      ::shutdown(fd, SHUT_WR);
      ::close(fd);
    }
    Forget(client, true);
  }
}

std::unique_ptr<HttpFront> HttpFront::Start(const std::string& bind, int port,
                                            const HttpLimits& limits, HttpRouter* router) {
  if (limits.threads < 1) throw core::Error("http: 'threads' must be >= 1");
  std::unique_ptr<HttpFront> f(new HttpFront());
  f->impl_ = std::make_unique<Impl>();
  Impl& m = *f->impl_;
  m.limits = limits;
  m.router = router;
  m.busy_cap = std::max(2, limits.threads / 4);
  m.listen_fd = Listen(bind, port);
  if (m.listen_fd < 0) {
    throw core::Error("http: cannot listen on " + bind + ":" + std::to_string(port) +
                      " (in use, or not an address of this host)");
  }
  sockaddr_storage a{};
  socklen_t n = sizeof a;
  getsockname(m.listen_fd, reinterpret_cast<sockaddr*>(&a), &n);
  m.port = ntohs(a.ss_family == AF_INET6 ? reinterpret_cast<sockaddr_in6*>(&a)->sin6_port
                                         : reinterpret_cast<sockaddr_in*>(&a)->sin_port);
  if (::pipe2(m.wake, O_NONBLOCK | O_CLOEXEC) != 0) {
    ::close(m.listen_fd);
    throw core::Error("http: cannot create a pipe: " + std::string(std::strerror(errno)));
  }
  router->SetListening(m.listen_fd);
  m.gate = std::thread([&m] { m.GateLoop(); });
  for (int i = 0; i < limits.threads; ++i) m.workers.emplace_back([&m] { m.WorkerLoop(); });
  return f;
}

HttpFront::~HttpFront() { Stop(); }

void HttpFront::Stop() {
  if (!impl_ || impl_->stopping.exchange(true)) return;
  Impl& m = *impl_;
  m.router->SetListening(-1);  // ends chunked responses (the MJPEG stream)
  (void)!::write(m.wake[1], "x", 1);
  if (m.gate.joinable()) m.gate.join();
  {
    std::lock_guard<std::mutex> lock(m.mu);
    m.cv.notify_all();
  }
  for (auto& t : m.workers) t.join();
  for (auto& c : m.waiting) ::close(c.fd);
  for (auto& c : m.ready) ::close(c.fd);
  m.waiting.clear();
  m.ready.clear();
  ::close(m.listen_fd);
  ::close(m.wake[0]);
  ::close(m.wake[1]);
}

int HttpFront::Port() const { return impl_->port; }

HttpFrontStats HttpFront::Stats() const {
  const Impl& m = *impl_;
  HttpFrontStats s;
  s.accepted = m.accepted;
  s.served = m.served;
  s.header_timeouts = m.header_timeouts;
  s.body_timeouts = m.body_timeouts;
  s.too_large = m.too_large;
  s.evicted = m.evicted;
  s.refused = m.refused;
  s.closed_early = m.closed_early;
  return s;
}

std::string HttpFront::MetricsText() const {
  const HttpFrontStats s = Stats();
  std::ostringstream o;
  o << "# HELP p2cws_http_connections_total Dashboard connections by outcome\n"
       "# TYPE p2cws_http_connections_total counter\n";
  const std::pair<const char*, int64_t> rows[] = {{"accepted", s.accepted},
                                                  {"served", s.served},
                                                  {"header_timeout", s.header_timeouts},
                                                  {"body_timeout", s.body_timeouts},
                                                  {"header_too_large", s.too_large},
                                                  {"evicted", s.evicted},
                                                  {"refused", s.refused},
                                                  {"closed_early", s.closed_early}};
  for (const auto& [name, v] : rows) {
    o << "p2cws_http_connections_total{outcome=\"" << name << "\"} " << v << "\n";
  }
  return o.str();
}

}  // namespace p2cws::service
