// UDP transport to and from the RSU's radio: the road-side radio (or a router / V2X gateway in
// front of it) forwards GeoNetworking packets carried in UDP datagrams. The codec never touches
// the network; these two small classes do, and nothing else in p2cws_v2x does.
//
//   UdpSender tx("192.0.2.10", 4400);           // resolves once; throws core::Error naming it
//   tx.Send(datagram);                          // false (counted) when the kernel refuses it
//   UdpReceiver rx("0.0.0.0", 4401);            // binds; throws core::Error naming the address
//   std::optional<std::vector<uint8_t>> d = rx.Receive(50);   // waits up to 50 ms
//
// Datagrams larger than `max_bytes` are received truncated by the kernel and reported so (the
// caller counts them as oversized); the receive buffer is max_bytes + 1 to detect that.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace p2cws::v2x {

class UdpSender {
 public:
  UdpSender(const std::string& host, uint16_t port);
  ~UdpSender();
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;
  bool Send(const std::vector<uint8_t>& datagram);
  int64_t sent() const { return sent_; }
  int64_t failed() const { return failed_; }

 private:
  int fd_ = -1;
  std::vector<uint8_t> addr_;  // sockaddr storage
  int64_t sent_ = 0, failed_ = 0;
};

struct ReceivedDatagram {
  std::vector<uint8_t> bytes;
  bool truncated = false;  // larger than the receiver's max_bytes
};

class UdpReceiver {
 public:
  UdpReceiver(const std::string& bind_host, uint16_t port, size_t max_bytes = 2048);
  ~UdpReceiver();
  UdpReceiver(const UdpReceiver&) = delete;
  UdpReceiver& operator=(const UdpReceiver&) = delete;
  // Waits up to timeout_ms (0: poll) for one datagram.
  std::optional<ReceivedDatagram> Receive(int timeout_ms);
  uint16_t port() const { return port_; }  // the bound port (useful when 0 was asked for)

 private:
  int fd_ = -1;
  size_t max_bytes_;
  uint16_t port_ = 0;
  std::vector<uint8_t> buf_;
};

}  // namespace p2cws::v2x
