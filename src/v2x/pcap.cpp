#include "v2x/pcap.h"

#include <cstring>

#include "core/error.h"

namespace p2cws::v2x {

namespace {

constexpr uint32_t kMagicUs = 0xA1B2C3D4;
constexpr uint32_t kMagicNs = 0xA1B23C4D;
constexpr uint32_t kSnapLen = 65535;
constexpr uint32_t kMaxRecordBytes = 262144;

void PutLe32(std::ofstream& o, uint32_t v) {
  const char b[4] = {static_cast<char>(v), static_cast<char>(v >> 8), static_cast<char>(v >> 16),
                     static_cast<char>(v >> 24)};
  o.write(b, 4);
}
void PutLe16(std::ofstream& o, uint16_t v) {
  const char b[2] = {static_cast<char>(v), static_cast<char>(v >> 8)};
  o.write(b, 2);
}

uint32_t Get32(const uint8_t* p, bool swap) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  if (swap) v = __builtin_bswap32(v);
  return v;
}

}  // namespace

PcapWriter::PcapWriter(const std::string& path) : path_(path), out_(path, std::ios::binary) {
  if (!out_) throw core::Error("pcap: cannot create " + path);
  // Global header (little-endian host order as written by libpcap on x86).
  PutLe32(out_, kMagicUs);
  PutLe16(out_, 2);
  PutLe16(out_, 4);
  PutLe32(out_, 0);  // thiszone
  PutLe32(out_, 0);  // sigfigs
  PutLe32(out_, kSnapLen);
  PutLe32(out_, kPcapLinkTypeEthernet);
  out_.flush();
  if (!out_) throw core::Error("pcap: cannot write " + path);
}

void PcapWriter::Write(int64_t utc_us, const std::vector<uint8_t>& frame) {
  if (frame.size() > kSnapLen) throw core::Error("pcap: frame larger than the snap length");
  const int64_t sec = utc_us >= 0 ? utc_us / 1000000 : 0;
  const int64_t usec = utc_us >= 0 ? utc_us % 1000000 : 0;
  PutLe32(out_, static_cast<uint32_t>(sec));
  PutLe32(out_, static_cast<uint32_t>(usec));
  PutLe32(out_, static_cast<uint32_t>(frame.size()));
  PutLe32(out_, static_cast<uint32_t>(frame.size()));
  out_.write(reinterpret_cast<const char*>(frame.data()),
             static_cast<std::streamsize>(frame.size()));
  out_.flush();
  if (!out_) throw core::Error("pcap: write to " + path_ + " failed");
  ++records_;
}

std::vector<PcapRecord> ReadPcap(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::Error("pcap: cannot open " + path);
  uint8_t gh[24];
  if (!in.read(reinterpret_cast<char*>(gh), sizeof gh)) {
    throw core::Error("pcap: " + path + ": no global header");
  }
  uint32_t magic;
  std::memcpy(&magic, gh, 4);
  bool swap = false, nanos = false;
  if (magic == kMagicUs || magic == kMagicNs) {
    nanos = magic == kMagicNs;
  } else if (__builtin_bswap32(magic) == kMagicUs || __builtin_bswap32(magic) == kMagicNs) {
    swap = true;
    nanos = __builtin_bswap32(magic) == kMagicNs;
  } else {
    throw core::Error("pcap: " + path + ": not a pcap file (pcapng is not read)");
  }
  const uint32_t link = Get32(gh + 20, swap);
  if (link != kPcapLinkTypeEthernet) {
    throw core::Error("pcap: " + path + ": link type " + std::to_string(link) +
                      ", only Ethernet (1) is read");
  }
  std::vector<PcapRecord> records;
  uint8_t rh[16];
  while (in.read(reinterpret_cast<char*>(rh), sizeof rh)) {
    const uint32_t sec = Get32(rh, swap), frac = Get32(rh + 4, swap), incl = Get32(rh + 8, swap);
    if (incl > kMaxRecordBytes) {
      throw core::Error("pcap: " + path + ": record " + std::to_string(records.size()) +
                        " claims " + std::to_string(incl) + " bytes");
    }
    PcapRecord r;
    r.utc_us = int64_t{sec} * 1000000 + (nanos ? frac / 1000 : frac);
    r.frame.resize(incl);
    if (!in.read(reinterpret_cast<char*>(r.frame.data()), incl)) {
      throw core::Error("pcap: " + path + ": record " + std::to_string(records.size()) +
                        " truncated");
    }
    records.push_back(std::move(r));
  }
  if (in.gcount() != 0) {
    throw core::Error("pcap: " + path + ": truncated record header after record " +
                      std::to_string(records.size()));
  }
  return records;
}

}  // namespace p2cws::v2x
