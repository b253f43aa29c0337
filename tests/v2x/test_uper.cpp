// UPER primitives against encodings worked out by hand from ITU-T X.691 (clause numbers in
// uper.h). Each expected byte string is derived in the comment above it.
#include <gtest/gtest.h>

#include "v2x/uper.h"

namespace p2cws::v2x {
namespace {

std::vector<uint8_t> Bytes(std::initializer_list<int> b) {
  std::vector<uint8_t> v;
  for (int x : b) v.push_back(static_cast<uint8_t>(x));
  return v;
}

UperFailure FailureOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const UperError& e) {
    return e.failure();
  }
  ADD_FAILURE() << "no UperError thrown";
  return UperFailure::kConstraint;
}

TEST(Uper, BitsForRange) {
  EXPECT_EQ(BitsForRange(0, 0), 0);
  EXPECT_EQ(BitsForRange(0, 1), 1);
  EXPECT_EQ(BitsForRange(0, 255), 8);
  EXPECT_EQ(BitsForRange(1, 127), 7);
  EXPECT_EQ(BitsForRange(0, 3601), 12);                  // HeadingValue
  EXPECT_EQ(BitsForRange(-900000000, 900000001), 31);    // Latitude
  EXPECT_EQ(BitsForRange(-1800000000, 1800000001), 32);  // Longitude
  EXPECT_EQ(BitsForRange(0, 4398046511103LL), 42);       // TimestampIts
  EXPECT_EQ(BitsForRange(-132768, 132767), 19);          // DistanceValue
}

TEST(Uper, ConstrainedIntegersAreMinimalBitFields) {
  BitWriter w;
  w.WriteConstrained(5, 0, 255, "a");   // 00000101
  w.WriteConstrained(10, 1, 127, "b");  // 10 - 1 = 9 in 7 bits: 0001001
  w.WriteConstrained(7, 7, 7, "c");     // single value: no bits
  // 00000101 0001001 + one zero pad bit -> 05 12
  EXPECT_EQ(w.bit_size(), 15u);
  EXPECT_EQ(w.Finish(), Bytes({0x05, 0x12}));
  const auto pdu = w.Finish();
  BitReader r(pdu.data(), pdu.size());
  EXPECT_EQ(r.ReadConstrained(0, 255, "a"), 5);
  EXPECT_EQ(r.ReadConstrained(1, 127, "b"), 10);
  EXPECT_EQ(r.ReadConstrained(7, 7, "c"), 7);
  r.ExpectEnd("test");
}

TEST(Uper, EmptyEncodingIsOneZeroOctet) {
  BitWriter w;
  EXPECT_EQ(w.Finish(), Bytes({0x00}));  // X.691 11.1
}

TEST(Uper, ExtensibleIntegerOutsideRootUsesUnconstrainedForm) {
  // (1..255, ...) with 300: extension bit 1, length octet 2, 0x012C:
  // 1 00000010 00000001 00101100 + 7 pad -> 10000001 00000000 10010110 00000000
  BitWriter w;
  w.WriteConstrainedExt(300, 1, 255, "radius");
  EXPECT_EQ(w.Finish(), Bytes({0x81, 0x00, 0x96, 0x00}));
  const auto pdu = w.Finish();
  BitReader r(pdu.data(), pdu.size());
  bool in_root = true;
  EXPECT_EQ(r.ReadConstrainedExt(1, 255, "radius", &in_root), 300);
  EXPECT_FALSE(in_root);
  // In the root: 0, then 200 - 1 = 199 = 11000111 in 8 bits -> 0 11000111 + pad -> 63 80
  BitWriter w2;
  w2.WriteConstrainedExt(200, 1, 255, "radius");
  EXPECT_EQ(w2.Finish(), Bytes({0x63, 0x80}));
}

TEST(Uper, UnconstrainedAndSemiConstrainedIntegers) {
  // -1: length 1, 0xFF; -129: length 2, 0xFF7F; 128 semi-constrained (lb 0): length 1, 0x80.
  BitWriter w;
  w.WriteUnconstrained(-1);
  w.WriteUnconstrained(-129);
  w.WriteSemiConstrained(128, 0, "s");
  EXPECT_EQ(w.Finish(), Bytes({0x01, 0xFF, 0x02, 0xFF, 0x7F, 0x01, 0x80}));
  const auto pdu = w.Finish();
  BitReader r(pdu.data(), pdu.size());
  EXPECT_EQ(r.ReadUnconstrained("u"), -1);
  EXPECT_EQ(r.ReadUnconstrained("u"), -129);
  EXPECT_EQ(r.ReadSemiConstrained(0, "s"), 128);
}

TEST(Uper, NormallySmallNumbersAndEnumerations) {
  BitWriter w;
  w.WriteNormallySmall(5);       // 0 000101
  w.WriteEnum(2, 3, true, "e");  // extension bit 0, index 2 of 3 in 2 bits: 0 10
  // 0000101 010 + 6 pad -> 00001010 10000000
  EXPECT_EQ(w.Finish(), Bytes({0x0A, 0x80}));
  const auto pdu = w.Finish();
  BitReader r(pdu.data(), pdu.size());
  EXPECT_EQ(r.ReadNormallySmall("n"), 5u);
  EXPECT_EQ(r.ReadEnum(3, true, "e"), 2);
  // An extension value of an extensible enumeration: 1 then normally small index 0.
  const auto ext = Bytes({0x80});  // 1 0 000000 -> index 0 of the extension
  BitReader r2(ext.data(), ext.size());
  EXPECT_EQ(r2.ReadEnum(3, true, "e"), -1);
}

TEST(Uper, Lengths) {
  BitWriter w;
  w.WriteUnconstrainedLength(200, "l");  // 10 000000 11001000
  w.WriteLength(5, 1, 8, "s");           // 5 - 1 = 4 in 3 bits: 100
  w.WriteLengthExt(3, 1, 128, "x");      // 0 then 2 in 7 bits: 0 0000010
  // 10000000 11001000 | 100 0 0000010 + 5 pad -> 80 C8 | 10000000 01000000 = 80 40
  EXPECT_EQ(w.Finish(), Bytes({0x80, 0xC8, 0x80, 0x40}));
  const auto pdu = w.Finish();
  BitReader r(pdu.data(), pdu.size());
  EXPECT_EQ(r.ReadUnconstrainedLength("l"), 200u);
  EXPECT_EQ(r.ReadLength(1, 8, "s"), 5u);
  EXPECT_EQ(r.ReadLengthExt(1, 128, "x"), 3u);
}

TEST(Uper, OpenTypeAndSkippedExtensions) {
  // A SEQUENCE's extension part with two additions, the first present:
  // normally small length n-1 = 1 (0 000001), presence 1 0, open type: length 1, 0xAB;
  // then a marker byte 0x5A.
  BitWriter w;
  w.WriteBool(false);
  w.WriteBits(1, 6);
  w.WriteBool(true);
  w.WriteBool(false);
  w.WriteOpenType({0xAB});
  w.WriteBits(0x5A, 8);
  const auto pdu = w.Finish();
  BitReader r(pdu.data(), pdu.size());
  r.SkipSequenceExtensions("seq");
  EXPECT_EQ(r.ReadBits(8, "marker"), 0x5Au);
  r.ExpectEnd("seq");
}

TEST(Uper, DecoderErrorsNameTheirKind) {
  // 12-bit field holding 3602 > 3601: constraint. 0xE1 0x20 = 1110 0001 0010 -> 3602.
  const auto big = Bytes({0xE1, 0x20});
  EXPECT_EQ(FailureOf([&] {
              BitReader r(big.data(), big.size());
              r.ReadConstrained(0, 3601, "heading");
            }),
            UperFailure::kConstraint);
  // Only 8 bits for a 12-bit field: truncated.
  const auto one = Bytes({0xFF});
  EXPECT_EQ(FailureOf([&] {
              BitReader r(one.data(), one.size());
              r.ReadConstrained(0, 3601, "heading");
            }),
            UperFailure::kTruncated);
  // A whole octet left after the value: trailing.
  const auto two = Bytes({0x05, 0x00});
  EXPECT_EQ(FailureOf([&] {
              BitReader r(two.data(), two.size());
              r.ReadBits(8, "a");
              r.ExpectEnd("pdu");
            }),
            UperFailure::kTrailing);
  // Non-zero padding bits: trailing.
  const auto pad = Bytes({0x01});
  EXPECT_EQ(FailureOf([&] {
              BitReader r(pad.data(), pad.size());
              r.ReadBits(4, "a");
              r.ExpectEnd("pdu");
            }),
            UperFailure::kTrailing);
  // A fragmented length (11xxxxxx): refused.
  const auto frag = Bytes({0xC1, 0x00});
  EXPECT_EQ(FailureOf([&] {
              BitReader r(frag.data(), frag.size());
              r.ReadUnconstrainedLength("l");
            }),
            UperFailure::kUnsupported);
  // An open type longer than the input: truncated, never a read past the end.
  const auto open = Bytes({0x7F, 0x00});
  EXPECT_EQ(FailureOf([&] {
              BitReader r(open.data(), open.size());
              r.SkipOpenType("o");
            }),
            UperFailure::kTruncated);
}

TEST(Uper, EncoderRefusesValuesOutsideTheConstraint) {
  BitWriter w;
  EXPECT_THROW(w.WriteConstrained(3602, 0, 3601, "heading"), core::Error);
  EXPECT_THROW(w.WriteConstrained(-1, 0, 255, "x"), core::Error);
  EXPECT_THROW(w.WriteUnconstrainedLength(20000, "l"), core::Error);
}

}  // namespace
}  // namespace p2cws::v2x
