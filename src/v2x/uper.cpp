#include "v2x/uper.h"

#include <limits>

namespace p2cws::v2x {

namespace {

std::string Field(const char* field) { return field ? field : "(value)"; }

[[noreturn]] void Fail(UperFailure f, const char* field, const std::string& what) {
  throw UperError(f, Field(field) + ": " + what);
}

// Minimum number of octets holding `v` as an unsigned binary number (at least one).
int OctetsUnsigned(uint64_t v) {
  int n = 1;
  while (n < 8 && (v >> (8 * n)) != 0) ++n;
  return n;
}

// Minimum number of octets holding `v` in two's complement (at least one).
int OctetsSigned(int64_t v) {
  int n = 1;
  while (n < 8) {
    const int64_t lo = -(int64_t{1} << (8 * n - 1));
    const int64_t hi = (int64_t{1} << (8 * n - 1)) - 1;
    if (v >= lo && v <= hi) break;
    ++n;
  }
  return n;
}

}  // namespace

int BitsForRange(int64_t lb, int64_t ub) {
  const uint64_t span = static_cast<uint64_t>(ub) - static_cast<uint64_t>(lb);
  int bits = 0;
  while (bits < 64 && (span >> bits) != 0) ++bits;
  return bits;
}

// ---- BitWriter ----------------------------------------------------------------------------------

void BitWriter::WriteBits(uint64_t value, int nbits) {
  for (int i = nbits - 1; i >= 0; --i) {
    if (bits_ % 8 == 0) buf_.push_back(0);
    if ((value >> i) & 1) buf_.back() |= static_cast<uint8_t>(0x80u >> (bits_ % 8));
    ++bits_;
  }
}

void BitWriter::WriteConstrained(int64_t value, int64_t lb, int64_t ub, const char* field) {
  if (value < lb || value > ub) {
    throw core::Error("UPER encode: " + Field(field) + " = " + std::to_string(value) +
                      " outside (" + std::to_string(lb) + ".." + std::to_string(ub) + ")");
  }
  WriteBits(static_cast<uint64_t>(value) - static_cast<uint64_t>(lb), BitsForRange(lb, ub));
}

void BitWriter::WriteConstrainedExt(int64_t value, int64_t lb, int64_t ub, const char* field) {
  if (value >= lb && value <= ub) {
    WriteBool(false);
    WriteConstrained(value, lb, ub, field);
  } else {
    WriteBool(true);
    WriteUnconstrained(value);
  }
}

void BitWriter::WriteSemiConstrained(int64_t value, int64_t lb, const char* field) {
  if (value < lb) {
    throw core::Error("UPER encode: " + Field(field) + " below its lower bound");
  }
  const uint64_t v = static_cast<uint64_t>(value) - static_cast<uint64_t>(lb);
  const int n = OctetsUnsigned(v);
  WriteUnconstrainedLength(n, field);
  WriteBits(v, 8 * n);
}

void BitWriter::WriteUnconstrained(int64_t value) {
  const int n = OctetsSigned(value);
  WriteUnconstrainedLength(n, "integer");
  WriteBits(static_cast<uint64_t>(value), 8 * n);
}

void BitWriter::WriteNormallySmall(uint64_t n) {
  if (n <= 63) {
    WriteBool(false);
    WriteBits(n, 6);
  } else {
    WriteBool(true);
    WriteSemiConstrained(static_cast<int64_t>(n), 0, "normally small number");
  }
}

void BitWriter::WriteLength(size_t n, size_t lb, size_t ub, const char* field) {
  WriteConstrained(static_cast<int64_t>(n), static_cast<int64_t>(lb), static_cast<int64_t>(ub),
                   field);
}

void BitWriter::WriteLengthExt(size_t n, size_t lb, size_t ub, const char* field) {
  if (n < lb) {
    throw core::Error("UPER encode: " + Field(field) + ": " + std::to_string(n) +
                      " elements, at least " + std::to_string(lb) + " needed");
  }
  if (n <= ub) {
    WriteBool(false);
    WriteLength(n, lb, ub, field);
  } else {
    WriteBool(true);
    WriteUnconstrainedLength(n, field);
  }
}

void BitWriter::WriteUnconstrainedLength(size_t n, const char* field) {
  if (n < 128) {
    WriteBits(n, 8);
  } else if (n < 16384) {
    WriteBits(0x8000u | n, 16);
  } else {
    throw core::Error("UPER encode: " + Field(field) + ": length " + std::to_string(n) +
                      " needs fragmentation (not supported)");
  }
}

void BitWriter::WriteEnum(int index, int root_count, bool extensible, const char* field) {
  if (extensible) WriteBool(false);
  WriteConstrained(index, 0, root_count - 1, field);
}

void BitWriter::WriteOctets(const uint8_t* data, size_t n) {
  for (size_t i = 0; i < n; ++i) WriteBits(data[i], 8);
}

void BitWriter::WriteOpenType(const std::vector<uint8_t>& complete_encoding) {
  WriteUnconstrainedLength(complete_encoding.size(), "open type");
  WriteOctets(complete_encoding.data(), complete_encoding.size());
}

std::vector<uint8_t> BitWriter::Finish() const {
  if (buf_.empty()) return {0};
  return buf_;  // the unused low bits of the last octet are already zero
}

// ---- BitReader ----------------------------------------------------------------------------------

uint64_t BitReader::ReadBits(int nbits, const char* field) {
  if (static_cast<size_t>(nbits) > bits_left()) {
    Fail(UperFailure::kTruncated, field,
         "truncated (needs " + std::to_string(nbits) + " bits at bit " + std::to_string(pos_) +
             ", " + std::to_string(bits_left()) + " left)");
  }
  uint64_t v = 0;
  for (int i = 0; i < nbits; ++i) {
    const uint8_t byte = data_[pos_ / 8];
    v = (v << 1) | ((byte >> (7 - pos_ % 8)) & 1u);
    ++pos_;
  }
  return v;
}

int64_t BitReader::ReadConstrained(int64_t lb, int64_t ub, const char* field) {
  const int bits = BitsForRange(lb, ub);
  const uint64_t v = ReadBits(bits, field);
  if (v > static_cast<uint64_t>(ub) - static_cast<uint64_t>(lb)) {
    Fail(UperFailure::kConstraint, field,
         "value " + std::to_string(static_cast<int64_t>(v + static_cast<uint64_t>(lb))) +
             " outside (" + std::to_string(lb) + ".." + std::to_string(ub) + ")");
  }
  return static_cast<int64_t>(v + static_cast<uint64_t>(lb));
}

int64_t BitReader::ReadConstrainedExt(int64_t lb, int64_t ub, const char* field, bool* in_root) {
  const bool ext = ReadBool(field);
  if (in_root) *in_root = !ext;
  if (!ext) return ReadConstrained(lb, ub, field);
  return ReadUnconstrained(field);
}

int64_t BitReader::ReadSemiConstrained(int64_t lb, const char* field) {
  const size_t n = ReadUnconstrainedLength(field);
  if (n == 0 || n > 8) {
    Fail(n == 0 ? UperFailure::kConstraint : UperFailure::kUnsupported, field,
         "integer of " + std::to_string(n) + " octets");
  }
  const uint64_t v = ReadBits(static_cast<int>(8 * n), field);
  const uint64_t max = static_cast<uint64_t>(std::numeric_limits<int64_t>::max());
  if (v > max - static_cast<uint64_t>(lb < 0 ? 0 : lb)) {
    Fail(UperFailure::kUnsupported, field, "integer wider than 63 bits");
  }
  return static_cast<int64_t>(v) + lb;
}

int64_t BitReader::ReadUnconstrained(const char* field) {
  const size_t n = ReadUnconstrainedLength(field);
  if (n == 0 || n > 8) {
    Fail(n == 0 ? UperFailure::kConstraint : UperFailure::kUnsupported, field,
         "integer of " + std::to_string(n) + " octets");
  }
  const int bits = static_cast<int>(8 * n);
  uint64_t v = ReadBits(bits, field);
  if (bits < 64 && (v >> (bits - 1)) & 1u) v |= ~uint64_t{0} << bits;  // sign-extend
  return static_cast<int64_t>(v);
}

uint64_t BitReader::ReadNormallySmall(const char* field) {
  if (!ReadBool(field)) return ReadBits(6, field);
  return static_cast<uint64_t>(ReadSemiConstrained(0, field));
}

size_t BitReader::ReadLength(size_t lb, size_t ub, const char* field) {
  return static_cast<size_t>(
      ReadConstrained(static_cast<int64_t>(lb), static_cast<int64_t>(ub), field));
}

size_t BitReader::ReadLengthExt(size_t lb, size_t ub, const char* field) {
  if (!ReadBool(field)) return ReadLength(lb, ub, field);
  const size_t n = ReadUnconstrainedLength(field);
  // An extension size: above the root (the standards only ever extend upwards), and the
  // elements still have to be in the input, one bit at least each.
  if (n < lb) Fail(UperFailure::kConstraint, field, "size below the lower bound");
  if (n > bits_left()) Fail(UperFailure::kTruncated, field, "list longer than the input");
  return n;
}

size_t BitReader::ReadUnconstrainedLength(const char* field) {
  if (!ReadBool(field)) return ReadBits(7, field);
  if (!ReadBool(field)) return ReadBits(14, field);
  Fail(UperFailure::kUnsupported, field, "fragmented length (>= 16K) not accepted");
}

int BitReader::ReadEnum(int root_count, bool extensible, const char* field) {
  if (extensible && ReadBool(field)) {
    const uint64_t idx = ReadNormallySmall(field);
    if (idx > 1000000) Fail(UperFailure::kUnsupported, field, "enumeration index too large");
    return -1 - static_cast<int>(idx);
  }
  return static_cast<int>(ReadConstrained(0, root_count - 1, field));
}

std::vector<uint8_t> BitReader::ReadOctets(size_t n, const char* field) {
  if (n * 8 > bits_left()) {
    Fail(UperFailure::kTruncated, field, "truncated (" + std::to_string(n) + " octets needed)");
  }
  std::vector<uint8_t> out(n);
  for (size_t i = 0; i < n; ++i) out[i] = static_cast<uint8_t>(ReadBits(8, field));
  return out;
}

void BitReader::SkipOpenType(const char* field) {
  const size_t n = ReadUnconstrainedLength(field);
  if (n * 8 > bits_left()) {
    Fail(UperFailure::kTruncated, field, "open type of " + std::to_string(n) + " octets truncated");
  }
  pos_ += n * 8;
}

void BitReader::SkipSequenceExtensions(const char* field) {
  // X.691 19.8: the number of extension additions as a "normally small length" (n - 1 in six
  // bits when n <= 64), then one presence bit each, then each present addition as an open type.
  size_t n;
  if (!ReadBool(field)) {
    n = ReadBits(6, field) + 1;
  } else {
    n = ReadUnconstrainedLength(field);
    if (n == 0) Fail(UperFailure::kConstraint, field, "zero extension additions");
  }
  if (n > bits_left()) Fail(UperFailure::kTruncated, field, "extension bitmap truncated");
  std::vector<bool> present(n);
  for (size_t i = 0; i < n; ++i) present[i] = ReadBool(field);
  for (size_t i = 0; i < n; ++i) {
    if (present[i]) SkipOpenType(field);
  }
}

void BitReader::ExpectEnd(const char* what) const {
  const size_t left = bits_left();
  if (left >= 8) {
    throw UperError(UperFailure::kTrailing, Field(what) + ": " + std::to_string(left / 8) +
                                                " trailing octet(s) after the value");
  }
  for (size_t p = pos_; p < size_bits_; ++p) {
    if ((data_[p / 8] >> (7 - p % 8)) & 1u) {
      throw UperError(UperFailure::kTrailing, Field(what) + ": non-zero padding bits");
    }
  }
}

}  // namespace p2cws::v2x
