// The dashboard's HTTP listener: its own accept loop in front of cpp-httplib's request handling,
// so that slow or stalled clients cannot hold the threads that answer requests
// (docs/SERVICE.md, "Slow clients").
//
//   accept ─▶ gate thread (one poll() loop over every waiting connection, non-blocking):
//             reads each connection's request head — and a body of up to gate_body_bytes —
//             within header_timeout_s of the accept (request_timeout_s for the body); a
//             connection that misses its deadline gets 408, a head over max_header_bytes 431,
//             and is closed. Waiting connections cost a socket and a buffer, no thread.
//         ─▶ ready queue ─▶ `threads` workers: one complete request each, answered by httplib
//             (Server::process_request on a Stream over the socket and the bytes the gate read),
//             then the connection is closed (no keep-alive, so every request passes the gate).
//
// cpp-httplib 0.11.4 has no public way to hand it an accepted socket, and its accept loop gives
// each socket to a worker before a byte is read; the protected Server::process_request on a
// Stream of our own is the extension point used here (service/http_router.h).
//
// Limits (HttpLimits): at most max_connections waiting for their request (the oldest waiting
// one is closed to admit a new one), per client address at most max_connections_per_client open
// (its oldest waiting one is closed; with none waiting the new one gets 503), and at most
// max(2, threads / 4) workers at once per client address (its other complete requests wait in
// the queue). A worker waits at most io_timeout_s for any one read or write, reads a body until
// request_timeout_s after the accept, and writes a response for at most response_timeout_s
// (not GET /stream.mjpg, which streams until the client leaves).
//
// Contract
//   Errors : Start throws core::Error when the address cannot be bound; nothing else throws.
//   Threads: Start's caller, the gate, the workers; Stop joins them all.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace p2cws::service {

struct HttpLimits {
  int threads = 32;                      // request workers
  double header_timeout_s = 5;           // accept -> request head complete, else 408
  double request_timeout_s = 10;         // accept -> request body complete, else 408
  double io_timeout_s = 2;               // a worker's wait for one read / write
  double response_timeout_s = 20;        // writing one response (not /stream.mjpg)
  int max_connections = 512;             // waiting for their request, all clients together
  int max_connections_per_client = 128;  // open (waiting + queued + answered) per address
  size_t max_header_bytes = 16384;       // request line and headers, else 431
  size_t gate_body_bytes = 65536;        // bodies up to this are read before a worker is used
  size_t max_queued = 1024;              // complete requests waiting for a worker, else 503
};

struct HttpFrontStats {
  int64_t accepted = 0;         // connections
  int64_t served = 0;           // requests handed to httplib
  int64_t header_timeouts = 0;  // 408: head not complete in header_timeout_s
  int64_t body_timeouts = 0;    // 408: body not complete in request_timeout_s
  int64_t too_large = 0;        // 431
  int64_t evicted = 0;          // waiting connections closed to admit newer ones
  int64_t refused = 0;          // 503: client at its cap, queue full, or no descriptor
  int64_t closed_early = 0;     // the client went away before its request was complete
};

class HttpRouter;  // service/http_router.h

class HttpFront {
 public:
  // Binds `bind`:`port` (0: any free port) and starts the gate and the workers. `router` must
  // outlive this object.
  static std::unique_ptr<HttpFront> Start(const std::string& bind, int port,
                                          const HttpLimits& limits, HttpRouter* router);
  ~HttpFront();
  HttpFront(const HttpFront&) = delete;
  HttpFront& operator=(const HttpFront&) = delete;
  void Stop();  // idempotent
  int Port() const;
  HttpFrontStats Stats() const;
  // Prometheus text of the counters (p2cws_http_connections_total{outcome=...}).
  std::string MetricsText() const;

 private:
  HttpFront() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace p2cws::service
