// Canonical Octet Encoding Rules (COER, ITU-T X.696 §§ 8-27 with the canonical restrictions of
// § 12.3) — the encoding IEEE 1609.2 and ETSI TS 103 097 prescribe for certificates and secured
// messages. Only what those modules use is here:
//   * fixed-size unsigned integers (Uint8/16/32/64) and signed ones whose range fits 1/2/4/8
//     octets (X.696 § 10.3: a constrained INTEGER takes the smallest of those that holds it);
//   * unconstrained / semi-constrained INTEGERs (Psid, minChainLength): a length determinant,
//     then the minimal big-endian octets (two's complement when the lower bound is negative);
//   * length determinants (§ 8.6): one octet < 128, else 0x80 | n followed by n octets;
//     canonical = the short form when it fits, no leading zero octet in the long form;
//   * the SEQUENCE preamble (§ 16): extension bit (when the type has `...`) then one presence
//     bit per OPTIONAL / DEFAULT component, MSB first, padded with zero bits to an octet;
//   * CHOICE tags (§ 20): context-specific class (bits 10) and the tag number in 6 bits
//     (numbers < 63 only: the 1609.2 module has no more than 8 alternatives); an extension
//     alternative is wrapped as an open type (length determinant + its encoding);
//   * ENUMERATED (§ 11): values 0..127 in one octet;
//   * SEQUENCE OF (§ 17): a quantity field (length determinant + minimal unsigned count);
//   * extension additions of a SEQUENCE (§ 16.4): a bit-string presence bitmap (length,
//     unused-bit count, bits) then each present addition as an open type. The reader skips
//     them; the writer never produces any.
//
//   CoerWriter w;  w.Preamble({true, false});  w.U8(3);  w.Tag(1);  w.UnsignedInteger(639);
//   CoerReader r(w.bytes());  uint8_t pre = r.Preamble(2);  ...  r.ExpectEnd("Certificate");
//
// The reader throws CoerError (a core::Error) naming what it was reading for every truncation,
// a non-canonical length or integer, a tag of another class, nonzero padding or trailing data.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include "core/error.h"

namespace p2cws::v2x::sec {

class CoerError : public core::Error {
 public:
  explicit CoerError(const std::string& what) : core::Error("COER: " + what) {}
};

class CoerWriter {
 public:
  void U8(uint8_t v) { b_.push_back(v); }
  void U16(uint16_t v);
  void U32(uint32_t v);
  void U64(uint64_t v);
  void I32(int32_t v) { U32(static_cast<uint32_t>(v)); }  // a range that needs 4 octets
  void Length(size_t n);
  // Fixed-size OCTET STRING (no length): HashedId8, EccP256 coordinates, ...
  void Fixed(const uint8_t* p, size_t n) { b_.insert(b_.end(), p, p + n); }
  void Fixed(const std::vector<uint8_t>& v) { b_.insert(b_.end(), v.begin(), v.end()); }
  // Variable-size OCTET STRING / UTF8String: length determinant + octets.
  void OctetString(const uint8_t* p, size_t n);
  void OctetString(const std::vector<uint8_t>& v) { OctetString(v.data(), v.size()); }
  void UnsignedInteger(uint64_t v);  // lower bound 0, no upper bound
  void SignedInteger(int64_t v);     // no bounds
  void Quantity(size_t n);           // SEQUENCE OF count
  void Enumerated(unsigned v);       // 0..127
  void Tag(unsigned number);         // context-specific CHOICE tag, number < 63
  void Preamble(std::initializer_list<bool> bits);
  // Open type: length determinant + an encoding made separately.
  void OpenType(const std::vector<uint8_t>& encoding) { OctetString(encoding); }
  void Append(const std::vector<uint8_t>& v) { Fixed(v); }

  const std::vector<uint8_t>& bytes() const { return b_; }
  std::vector<uint8_t> Take() { return std::move(b_); }
  size_t size() const { return b_.size(); }

 private:
  std::vector<uint8_t> b_;
};

class CoerReader {
 public:
  CoerReader(const uint8_t* data, size_t size) : d_(data), n_(size) {}
  explicit CoerReader(const std::vector<uint8_t>& v) : d_(v.data()), n_(v.size()) {}

  uint8_t U8(const char* what);
  uint16_t U16(const char* what);
  uint32_t U32(const char* what);
  uint64_t U64(const char* what);
  int32_t I32(const char* what) { return static_cast<int32_t>(U32(what)); }
  size_t Length(const char* what);
  // Returns a pointer into the buffer; advances by n.
  const uint8_t* Fixed(size_t n, const char* what);
  std::vector<uint8_t> FixedVector(size_t n, const char* what);
  // Variable-size OCTET STRING, with its size constraint [min_size, max_size].
  std::vector<uint8_t> OctetString(const char* what, size_t min_size = 0,
                                   size_t max_size = SIZE_MAX);
  uint64_t UnsignedInteger(const char* what);
  int64_t SignedInteger(const char* what);
  size_t Quantity(const char* what);
  unsigned Enumerated(const char* what);
  unsigned Tag(const char* what);
  // `nbits` (1..8) presence bits; returns them right-aligned (first bit = bit nbits-1). Nonzero
  // padding is an error.
  unsigned Preamble(unsigned nbits, const char* what);
  // Skips an open type (length + octets); returns its contents' size.
  size_t SkipOpenType(const char* what);
  // After a preamble whose extension bit is set: reads the extension presence bitmap and skips
  // every present addition.
  void SkipExtensions(const char* what);
  void ExpectEnd(const char* what) const;

  size_t position() const { return pos_; }
  size_t remaining() const { return n_ - pos_; }
  const uint8_t* data() const { return d_; }

 private:
  void Need(size_t k, const char* what) const;
  const uint8_t* d_;
  size_t n_;
  size_t pos_ = 0;
};

}  // namespace p2cws::v2x::sec
