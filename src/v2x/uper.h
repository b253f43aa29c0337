// ASN.1 Unaligned Packed Encoding Rules (UPER, ITU-T X.691 with ALIGNED off): the bit-level
// primitives the ETSI messages are built from. Hand-written for the few types CAM, DENM and CPM
// use; every clause cited is from X.691 (2021).
//
// Contract
//   BitWriter: append-only; Write* throw core::Error when a value breaks its constraint (that is
//     a bug in the caller or a value the message builder failed to clamp).
//   BitReader: reads from a byte span; Read* throw UperError (a core::Error) naming the field and
//     whether the input was truncated, broke a constraint, or used a form this decoder refuses
//     (fragmented lengths, integers wider than 64 bits). Never reads past the end.
//   Sizes: every length is bounded by the input size, so a decoder never allocates more than a
//     few times the input.
//
//   BitWriter w;
//   w.WriteConstrained(1800, 0, 3601, "heading");   // 12 bits
//   std::vector<uint8_t> pdu = w.Finish();         // zero-padded to an octet, X.691 11.1
//   BitReader r(pdu.data(), pdu.size());
//   int64_t h = r.ReadConstrained(0, 3601, "heading");
//   r.ExpectEnd("CAM");                            // only zero padding may remain
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/error.h"

namespace p2cws::v2x {

enum class UperFailure {
  kTruncated,    // the input ended inside a field
  kConstraint,   // a value outside its constraint
  kTrailing,     // bytes after the value, or non-zero padding bits (X.691 11.1)
  kUnsupported,  // a valid encoding this decoder refuses (fragmentation, > 64-bit integers)
};

class UperError : public core::Error {
 public:
  UperError(UperFailure failure, const std::string& what) : core::Error(what), failure_(failure) {}
  UperFailure failure() const { return failure_; }

 private:
  UperFailure failure_;
};

// Number of bits of a constrained whole number with the given range (X.691 12.2.2): the minimum
// bit-field that holds ub - lb; 0 when lb == ub.
int BitsForRange(int64_t lb, int64_t ub);

class BitWriter {
 public:
  void WriteBits(uint64_t value, int nbits);  // most significant bit first, nbits in [0, 64]
  void WriteBool(bool b) { WriteBits(b ? 1 : 0, 1); }
  // X.691 12.2.2: (value - lb) in BitsForRange(lb, ub) bits.
  void WriteConstrained(int64_t value, int64_t lb, int64_t ub, const char* field);
  // X.691 12.1: an extensible constraint (lb..ub, ...): one bit, 0 and the constrained form when
  // the value is in the root, 1 and the unconstrained form otherwise.
  void WriteConstrainedExt(int64_t value, int64_t lb, int64_t ub, const char* field);
  // X.691 12.2.4 / 12.2.3: semi-constrained (lb..MAX) and unconstrained whole numbers.
  void WriteSemiConstrained(int64_t value, int64_t lb, const char* field);
  void WriteUnconstrained(int64_t value);
  // X.691 11.6: normally small non-negative whole number (CHOICE / ENUMERATED extension index).
  void WriteNormallySmall(uint64_t n);
  // X.691 11.9.4.2: a length with an upper bound below 64K, as a constrained whole number.
  void WriteLength(size_t n, size_t lb, size_t ub, const char* field);
  // X.691 11.9.4.1 / 11.9.3.6: SIZE(lb..ub, ...) — extension bit then the root or open form.
  // Sizes below lb are refused (on decode too): no ETSI extension lowers a lower bound.
  void WriteLengthExt(size_t n, size_t lb, size_t ub, const char* field);
  // X.691 11.9.3.6-8: unconstrained length determinant, up to 16383 (no fragmentation).
  void WriteUnconstrainedLength(size_t n, const char* field);
  // X.691 14: ENUMERATED with `root_count` root values, index in the root.
  void WriteEnum(int index, int root_count, bool extensible, const char* field);
  void WriteOctets(const uint8_t* data, size_t n);
  // X.691 10.2: an open type (an extension addition): its complete encoding as an octet string.
  void WriteOpenType(const std::vector<uint8_t>& complete_encoding);

  size_t bit_size() const { return bits_; }
  // The PDU: padded with zero bits to a whole octet; an empty encoding becomes one 0x00 octet
  // (X.691 11.1).
  std::vector<uint8_t> Finish() const;

 private:
  std::vector<uint8_t> buf_;
  size_t bits_ = 0;
};

class BitReader {
 public:
  BitReader(const uint8_t* data, size_t size) : data_(data), size_bits_(size * 8) {}

  uint64_t ReadBits(int nbits, const char* field);
  bool ReadBool(const char* field) { return ReadBits(1, field) != 0; }
  int64_t ReadConstrained(int64_t lb, int64_t ub, const char* field);
  // Returns the value; `*in_root` (if given) says whether it came in the root form.
  int64_t ReadConstrainedExt(int64_t lb, int64_t ub, const char* field, bool* in_root = nullptr);
  int64_t ReadSemiConstrained(int64_t lb, const char* field);
  int64_t ReadUnconstrained(const char* field);
  uint64_t ReadNormallySmall(const char* field);
  size_t ReadLength(size_t lb, size_t ub, const char* field);
  size_t ReadLengthExt(size_t lb, size_t ub, const char* field);
  size_t ReadUnconstrainedLength(const char* field);
  // Root index (>= 0) or, for an extensible type with the extension bit set, -1 - extension index.
  int ReadEnum(int root_count, bool extensible, const char* field);
  std::vector<uint8_t> ReadOctets(size_t n, const char* field);
  // Skips one open type (an unknown extension addition or CHOICE alternative).
  void SkipOpenType(const char* field);
  // Skips the extension additions of a SEQUENCE whose extension bit was set (X.691 19.7-19.9).
  void SkipSequenceExtensions(const char* field);

  size_t bits_left() const { return size_bits_ - pos_; }
  size_t bit_pos() const { return pos_; }
  // X.691 11.1: after the outermost value only the zero padding of the last octet may remain.
  void ExpectEnd(const char* what) const;

 private:
  const uint8_t* data_;
  size_t size_bits_;
  size_t pos_ = 0;
};

}  // namespace p2cws::v2x
