// httplib's request handling (routing, parsing, responses) without its listener, for the
// dashboard's own front (service/http_front.h). Handlers are registered on it as on an
// httplib::Server; HttpFront hands it one complete request at a time.
#pragma once

#include <httplib.h>

namespace p2cws::service {

class HttpRouter : public httplib::Server {
 public:
  // Reads one request from `strm` and answers it with "Connection: close". False when the
  // client went away or the response could not be written.
  bool ServeOne(httplib::Stream& strm) {
    bool connection_closed = false;
    return process_request(strm, /*close_connection=*/true, connection_closed, nullptr);
  }
  // httplib runs chunked responses only while it has a listening socket: the front's, or -1
  // (stopping) to end them.
  void SetListening(int fd) { svr_sock_ = fd; }
};

}  // namespace p2cws::service
