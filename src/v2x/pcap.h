// Classic libpcap files (microsecond timestamps) with link type 1, Ethernet II: the frames carry
// ethertype 0x8947, so Wireshark / tshark dissect them as GeoNetworking -> BTP-B -> ITS.
//
//   PcapWriter pcap("out/v2x.pcap");                       // throws core::Error naming the path
//   pcap.Write(utc_us, WrapEthernet(gn_config, gn_packet));
//   for (const PcapRecord& r : ReadPcap("out/v2x.pcap")) ...  // tests, offline replay
//
// The writer flushes after each record, so a crash loses at most the record being written.
#pragma once

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace p2cws::v2x {

constexpr uint32_t kPcapLinkTypeEthernet = 1;

class PcapWriter {
 public:
  explicit PcapWriter(const std::string& path);
  // `utc_us`: the record timestamp (Unix epoch, microseconds).
  void Write(int64_t utc_us, const std::vector<uint8_t>& frame);
  int64_t records() const { return records_; }

 private:
  std::string path_;
  std::ofstream out_;
  int64_t records_ = 0;
};

struct PcapRecord {
  int64_t utc_us = 0;
  std::vector<uint8_t> frame;
};

// Reads a classic pcap file (either byte order, microsecond or nanosecond magic). Throws
// core::Error naming the file for a missing file, a bad header or a truncated record; a file
// with another link type is refused too.
std::vector<PcapRecord> ReadPcap(const std::string& path);

}  // namespace p2cws::v2x
