// UDP forwarding over loopback into the CAM receiver, and the pcap writer/reader (bad files are
// refused with the path in the message).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "v2x/cam_receiver.h"
#include "v2x/pcap.h"
#include "v2x/udp.h"
#include "v2x_samples.h"

namespace p2cws::v2x {
namespace {

using testing::CamDatagram;
using testing::kTestEpochUs;
using testing::PassengerCarCam;
using testing::TestSiteOrigin;

std::string TempPath(const std::string& name) {
  const std::string dir = std::string(P2CWS_BINARY_DIR) + "/tests/v2x/out";
  std::filesystem::create_directories(dir);
  return dir + "/" + name;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const core::Error& e) {
    return e.what();
  }
  return "";
}

TEST(Udp, LoopbackCamReachesTheReceiver) {
  UdpReceiver rx("127.0.0.1", 0, 1400);
  ASSERT_NE(rx.port(), 0);
  UdpSender tx("127.0.0.1", rx.port());
  const Cam cam = PassengerCarCam(77, kTestEpochUs, 481372000, 115762000, 1000, 900);
  ASSERT_TRUE(tx.Send(CamDatagram(cam, kTestEpochUs)));
  const auto got = rx.Receive(2000);
  ASSERT_TRUE(got.has_value());
  EXPECT_FALSE(got->truncated);
  CamReceiver cams(CamReceiverConfig{}, TestSiteOrigin());
  const auto r = cams.Receive(got->bytes.data(), got->bytes.size(), kTestEpochUs + 1000);
  ASSERT_TRUE(r.report.has_value()) << r.detail;
  EXPECT_EQ(r.report->station_id, 77u);
  // A datagram above the receiver's cap is flagged as truncated (counted as oversized upstream).
  ASSERT_TRUE(tx.Send(std::vector<uint8_t>(3000, 0xEE)));
  const auto big = rx.Receive(2000);
  ASSERT_TRUE(big.has_value());
  EXPECT_TRUE(big->truncated);
  EXPECT_EQ(big->bytes.size(), 1400u);
  EXPECT_FALSE(rx.Receive(0).has_value());  // nothing else pending
  EXPECT_EQ(tx.sent(), 2);
}

TEST(Udp, UnusableAddressesNameThemselves) {
  const std::string e = ErrorOf([] { UdpReceiver("192.0.2.1", 4401); });
  EXPECT_NE(e.find("192.0.2.1:4401"), std::string::npos) << e;
}

TEST(Pcap, WriteThenRead) {
  const std::string path = TempPath("rw.pcap");
  {
    PcapWriter w(path);
    w.Write(kTestEpochUs + 123456, {1, 2, 3});
    w.Write(kTestEpochUs + 2000000, std::vector<uint8_t>(1500, 7));
    EXPECT_EQ(w.records(), 2);
  }
  EXPECT_EQ(std::filesystem::file_size(path), 24u + 16 + 3 + 16 + 1500);
  const auto recs = ReadPcap(path);
  ASSERT_EQ(recs.size(), 2u);
  EXPECT_EQ(recs[0].utc_us, kTestEpochUs + 123456);
  EXPECT_EQ(recs[0].frame, (std::vector<uint8_t>{1, 2, 3}));
  EXPECT_EQ(recs[1].frame.size(), 1500u);
}

TEST(Pcap, BadFilesAreRefusedWithTheirPath) {
  EXPECT_NE(ErrorOf([] { ReadPcap("/nonexistent/x.pcap"); }).find("/nonexistent/x.pcap"),
            std::string::npos);
  const std::string junk = TempPath("junk.pcap");
  std::ofstream(junk) << "this is not a capture file at all";
  EXPECT_NE(ErrorOf([&] { ReadPcap(junk); }).find("not a pcap"), std::string::npos);
  const std::string cut = TempPath("cut.pcap");
  {
    PcapWriter w(cut);
    w.Write(kTestEpochUs, std::vector<uint8_t>(100, 1));
  }
  std::filesystem::resize_file(cut, 24 + 16 + 50);
  EXPECT_NE(ErrorOf([&] { ReadPcap(cut); }).find("record 0 truncated"), std::string::npos);
  EXPECT_NE(ErrorOf([] { PcapWriter w("/nonexistent/dir/x.pcap"); }).find("/nonexistent/dir"),
            std::string::npos);
}

}  // namespace
}  // namespace p2cws::v2x
