#include "v2x/security/coer.h"

namespace p2cws::v2x::sec {

namespace {
// Minimal big-endian octets of an unsigned value (at least one).
std::vector<uint8_t> MinimalUnsigned(uint64_t v) {
  std::vector<uint8_t> o;
  do {
    o.insert(o.begin(), static_cast<uint8_t>(v & 0xFF));
    v >>= 8;
  } while (v != 0);
  return o;
}
std::string At(const char* what, size_t pos) {
  return std::string(what) + " (offset " + std::to_string(pos) + ")";
}
}  // namespace

void CoerWriter::U16(uint16_t v) {
  b_.push_back(static_cast<uint8_t>(v >> 8));
  b_.push_back(static_cast<uint8_t>(v));
}
void CoerWriter::U32(uint32_t v) {
  U16(static_cast<uint16_t>(v >> 16));
  U16(static_cast<uint16_t>(v));
}
void CoerWriter::U64(uint64_t v) {
  U32(static_cast<uint32_t>(v >> 32));
  U32(static_cast<uint32_t>(v));
}

void CoerWriter::Length(size_t n) {
  if (n < 128) {
    b_.push_back(static_cast<uint8_t>(n));
    return;
  }
  const std::vector<uint8_t> o = MinimalUnsigned(n);
  b_.push_back(static_cast<uint8_t>(0x80 | o.size()));
  Fixed(o);
}

void CoerWriter::OctetString(const uint8_t* p, size_t n) {
  Length(n);
  Fixed(p, n);
}

void CoerWriter::UnsignedInteger(uint64_t v) {
  const std::vector<uint8_t> o = MinimalUnsigned(v);
  Length(o.size());
  Fixed(o);
}

void CoerWriter::SignedInteger(int64_t v) {
  // Minimal two's complement: drop a leading octet while the next one's sign bit agrees.
  std::vector<uint8_t> o(8);
  for (int i = 0; i < 8; ++i) o[i] = static_cast<uint8_t>(static_cast<uint64_t>(v) >> (56 - 8 * i));
  size_t k = 0;
  while (k < 7 && ((o[k] == 0x00 && !(o[k + 1] & 0x80)) || (o[k] == 0xFF && (o[k + 1] & 0x80))))
    ++k;
  Length(8 - k);
  Fixed(o.data() + k, 8 - k);
}

void CoerWriter::Quantity(size_t n) { UnsignedInteger(n); }

void CoerWriter::Enumerated(unsigned v) {
  if (v > 127) throw CoerError("ENUMERATED value " + std::to_string(v) + " > 127 not supported");
  b_.push_back(static_cast<uint8_t>(v));
}

void CoerWriter::Tag(unsigned number) {
  if (number >= 63) throw CoerError("tag number " + std::to_string(number) + " >= 63");
  b_.push_back(static_cast<uint8_t>(0x80 | number));
}

void CoerWriter::Preamble(std::initializer_list<bool> bits) {
  if (bits.size() == 0) return;
  uint8_t cur = 0;
  int used = 0;
  for (bool bit : bits) {
    cur = static_cast<uint8_t>(cur | (bit ? 0x80 >> used : 0));
    if (++used == 8) {
      b_.push_back(cur);
      cur = 0;
      used = 0;
    }
  }
  if (used > 0) b_.push_back(cur);
}

void CoerReader::Need(size_t k, const char* what) const {
  if (n_ - pos_ < k) {
    throw CoerError("truncated reading " + At(what, pos_) + ": needs " + std::to_string(k) +
                    " octet(s), " + std::to_string(n_ - pos_) + " left");
  }
}

uint8_t CoerReader::U8(const char* what) {
  Need(1, what);
  return d_[pos_++];
}
uint16_t CoerReader::U16(const char* what) {
  Need(2, what);
  const uint16_t v = static_cast<uint16_t>(d_[pos_] << 8 | d_[pos_ + 1]);
  pos_ += 2;
  return v;
}
uint32_t CoerReader::U32(const char* what) {
  const uint32_t hi = U16(what);
  return hi << 16 | U16(what);
}
uint64_t CoerReader::U64(const char* what) {
  const uint64_t hi = U32(what);
  return hi << 32 | U32(what);
}

size_t CoerReader::Length(const char* what) {
  const size_t at = pos_;
  const uint8_t first = U8(what);
  if (!(first & 0x80)) return first;
  const size_t k = first & 0x7F;
  if (k == 0 || k > 4) {
    throw CoerError("length determinant of " + At(what, at) + " with " + std::to_string(k) +
                    " octets");
  }
  Need(k, what);
  if (d_[pos_] == 0) throw CoerError("non-canonical length (leading zero) in " + At(what, at));
  size_t n = 0;
  for (size_t i = 0; i < k; ++i) n = n << 8 | d_[pos_ + i];
  pos_ += k;
  if (n < 128)
    throw CoerError("non-canonical long-form length " + std::to_string(n) + " in " + At(what, at));
  return n;
}

const uint8_t* CoerReader::Fixed(size_t n, const char* what) {
  Need(n, what);
  const uint8_t* p = d_ + pos_;
  pos_ += n;
  return p;
}

std::vector<uint8_t> CoerReader::FixedVector(size_t n, const char* what) {
  const uint8_t* p = Fixed(n, what);
  return {p, p + n};
}

std::vector<uint8_t> CoerReader::OctetString(const char* what, size_t min_size, size_t max_size) {
  const size_t at = pos_;
  const size_t n = Length(what);
  if (n < min_size || n > max_size) {
    throw CoerError(At(what, at) + ": size " + std::to_string(n) + " outside " +
                    std::to_string(min_size) + ".." +
                    (max_size == SIZE_MAX ? std::string("MAX") : std::to_string(max_size)));
  }
  return FixedVector(n, what);
}

uint64_t CoerReader::UnsignedInteger(const char* what) {
  const size_t at = pos_;
  const size_t n = Length(what);
  if (n == 0 || n > 8) {
    throw CoerError(At(what, at) + ": integer of " + std::to_string(n) + " octets");
  }
  const uint8_t* p = Fixed(n, what);
  if (n > 1 && p[0] == 0) throw CoerError(At(what, at) + ": non-canonical integer (leading 0)");
  uint64_t v = 0;
  for (size_t i = 0; i < n; ++i) v = v << 8 | p[i];
  return v;
}

int64_t CoerReader::SignedInteger(const char* what) {
  const size_t at = pos_;
  const size_t n = Length(what);
  if (n == 0 || n > 8) {
    throw CoerError(At(what, at) + ": integer of " + std::to_string(n) + " octets");
  }
  const uint8_t* p = Fixed(n, what);
  if (n > 1 && ((p[0] == 0 && !(p[1] & 0x80)) || (p[0] == 0xFF && (p[1] & 0x80))))
    throw CoerError(At(what, at) + ": non-canonical integer (redundant sign octet)");
  uint64_t v = (p[0] & 0x80) ? ~uint64_t{0} : 0;
  for (size_t i = 0; i < n; ++i) v = v << 8 | p[i];
  return static_cast<int64_t>(v);
}

size_t CoerReader::Quantity(const char* what) {
  const uint64_t q = UnsignedInteger(what);
  // Every element takes at least one octet: a larger count cannot be in the buffer.
  if (q > remaining()) {
    throw CoerError(std::string(what) + ": " + std::to_string(q) + " elements, only " +
                    std::to_string(remaining()) + " octets left");
  }
  return static_cast<size_t>(q);
}

unsigned CoerReader::Enumerated(const char* what) {
  const size_t at = pos_;
  const uint8_t v = U8(what);
  if (v & 0x80) throw CoerError(At(what, at) + ": ENUMERATED value > 127 not supported");
  return v;
}

unsigned CoerReader::Tag(const char* what) {
  const size_t at = pos_;
  const uint8_t t = U8(what);
  if ((t & 0xC0) != 0x80) {
    throw CoerError(At(what, at) + ": tag octet 0x" + std::to_string(t) +
                    " is not of the context-specific class");
  }
  if ((t & 0x3F) == 0x3F) throw CoerError(At(what, at) + ": multi-octet tag not supported");
  return t & 0x3F;
}

unsigned CoerReader::Preamble(unsigned nbits, const char* what) {
  if (nbits == 0) return 0;
  const size_t at = pos_;
  const uint8_t o = U8(what);
  const uint8_t padding_mask = static_cast<uint8_t>(0xFF >> nbits);
  if (o & padding_mask) throw CoerError(At(what, at) + ": nonzero padding bits in the preamble");
  return o >> (8 - nbits);
}

size_t CoerReader::SkipOpenType(const char* what) {
  const size_t n = Length(what);
  Fixed(n, what);
  return n;
}

void CoerReader::SkipExtensions(const char* what) {
  const size_t at = pos_;
  const size_t n = Length(what);
  if (n < 2) throw CoerError(At(what, at) + ": empty extension presence bitmap");
  const uint8_t unused = U8(what);
  if (unused > 7) throw CoerError(At(what, at) + ": " + std::to_string(unused) + " unused bits");
  const uint8_t* bits = Fixed(n - 1, what);
  if (bits[n - 2] & ((1u << unused) - 1))
    throw CoerError(At(what, at) + ": nonzero unused bits in the extension bitmap");
  for (size_t i = 0; i < n - 1; ++i)
    for (int b = 0; b < 8; ++b)
      if (bits[i] & (0x80 >> b)) SkipOpenType(what);
}

void CoerReader::ExpectEnd(const char* what) const {
  if (pos_ != n_) {
    throw CoerError(std::string(what) + ": " + std::to_string(n_ - pos_) +
                    " octet(s) after the end");
  }
}

}  // namespace p2cws::v2x::sec
