#include "v2x/signal_receiver.h"

#include "v2x/geonet.h"

namespace p2cws::v2x {

namespace {

SignalRejectReason FromGn(GnFailure f) {
  switch (f) {
    case GnFailure::kTruncated:
      return SignalRejectReason::kGnTruncated;
    case GnFailure::kTrailing:
      return SignalRejectReason::kGnTrailing;
    case GnFailure::kWrongVersion:
      return SignalRejectReason::kGnWrongVersion;
    case GnFailure::kSecured:
      return SignalRejectReason::kGnSecured;
    case GnFailure::kUnsupported:
    case GnFailure::kNotGeoNetworking:
      return SignalRejectReason::kGnUnsupported;
  }
  return SignalRejectReason::kGnUnsupported;
}

SignalRejectReason FromUper(UperFailure f) {
  switch (f) {
    case UperFailure::kTruncated:
      return SignalRejectReason::kTruncated;
    case UperFailure::kConstraint:
      return SignalRejectReason::kConstraint;
    case UperFailure::kTrailing:
      return SignalRejectReason::kTrailing;
    case UperFailure::kUnsupported:
      return SignalRejectReason::kUnsupportedEncoding;
  }
  return SignalRejectReason::kConstraint;
}

// Days from 1970-01-01 to y-m-d (proleptic Gregorian; H. Hinnant's days_from_civil).
int64_t DaysFromCivil(int64_t y, unsigned m, unsigned d) {
  y -= m <= 2;
  const int64_t era = (y >= 0 ? y : y - 399) / 400;
  const auto yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<int64_t>(doe) - 719468;
}

// The year of day `z` since 1970-01-01 (Hinnant's civil_from_days, year only).
int64_t YearOfDay(int64_t z) {
  z += 719468;
  const int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const auto doe = static_cast<unsigned>(z - era * 146097);
  const unsigned yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const unsigned doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const unsigned mp = (5 * doy + 2) / 153;
  const unsigned m = mp < 10 ? mp + 3 : mp - 9;
  return static_cast<int64_t>(yoe) + era * 400 + (m <= 2);
}

// Milliseconds from now to the instant moy (minute of the UTC year) + ms within the minute,
// taking the year (this or an adjacent one) that puts it nearest to now.
int64_t MsFromNow(int moy, int ms_in_minute, int64_t now_utc_us) {
  const int64_t now_ms = now_utc_us / 1000;
  const int64_t day = now_ms >= 0 ? now_ms / 86400000 : (now_ms - 86399999) / 86400000;
  const int64_t year = YearOfDay(day);
  int64_t best = 0;
  bool first = true;
  for (int64_t y = year - 1; y <= year + 1; ++y) {
    const int64_t t = DaysFromCivil(y, 1, 1) * 86400000 + int64_t{moy} * 60000 + ms_in_minute;
    const int64_t d = t - now_ms;
    if (first || (d < 0 ? -d : d) < (best < 0 ? -best : best)) best = d;
    first = false;
  }
  return best;
}

}  // namespace

const char* SignalRejectReasonName(SignalRejectReason r) {
  switch (r) {
    case SignalRejectReason::kNone:
      return "none";
    case SignalRejectReason::kOversized:
      return "oversized";
    case SignalRejectReason::kGnTruncated:
      return "gn_truncated";
    case SignalRejectReason::kGnTrailing:
      return "gn_trailing";
    case SignalRejectReason::kGnWrongVersion:
      return "gn_wrong_version";
    case SignalRejectReason::kGnSecured:
      return "gn_secured";
    case SignalRejectReason::kGnUnsupported:
      return "gn_unsupported";
    case SignalRejectReason::kNotSignalPort:
      return "not_mapem_spatem_port";
    case SignalRejectReason::kWrongMessageId:
      return "wrong_message_id";
    case SignalRejectReason::kWrongVersion:
      return "wrong_version";
    case SignalRejectReason::kTruncated:
      return "truncated";
    case SignalRejectReason::kConstraint:
      return "constraint";
    case SignalRejectReason::kTrailing:
      return "trailing";
    case SignalRejectReason::kUnsupportedEncoding:
      return "unsupported_encoding";
    case SignalRejectReason::kFuture:
      return "future";
    case SignalRejectReason::kStale:
      return "stale";
    case SignalRejectReason::kCount:
      break;
  }
  return "unknown";
}

int64_t SignalReceiverStats::rejected_total() const {
  int64_t n = 0;
  for (const int64_t r : rejected) n += r;
  return n;
}

SignalReceiver::Result SignalReceiver::Receive(const uint8_t* datagram, size_t size,
                                               int64_t now_utc_us, double t_s) {
  ++stats_.received;
  Result r;
  try {
    r = Process(datagram, size, now_utc_us, t_s);
  } catch (const GnError& e) {
    r.reason = FromGn(e.failure());
    r.detail = e.what();
  } catch (const UperError& e) {
    r.reason = FromUper(e.failure());
    r.detail = e.what();
  } catch (const core::Error& e) {
    r.reason = SignalRejectReason::kConstraint;
    r.detail = e.what();
  }
  if (r.reason != SignalRejectReason::kNone) {
    ++stats_.rejected[static_cast<size_t>(r.reason)];
  } else if (r.message_id == kMessageIdMapem) {
    ++stats_.mapem_accepted;
  } else {
    ++stats_.spatem_accepted;
  }
  return r;
}

SignalReceiver::Result SignalReceiver::Process(const uint8_t* datagram, size_t size,
                                               int64_t now_utc_us, double t_s) {
  Result r;
  if (size > config_.max_datagram_bytes) {
    r.reason = SignalRejectReason::kOversized;
    r.detail = std::to_string(size) + " bytes";
    return r;
  }
  const GnBtpPacket p = config_.framing == Framing::kEthernet ? ParseEthernetGnBtp(datagram, size)
                                                              : ParseGnBtp(datagram, size);
  if (p.destination_port != kBtpPortMapem && p.destination_port != kBtpPortSpatem) {
    r.reason = SignalRejectReason::kNotSignalPort;
    r.detail = "BTP-B port " + std::to_string(p.destination_port);
    return r;
  }
  const uint8_t want = p.destination_port == kBtpPortMapem ? kMessageIdMapem : kMessageIdSpatem;
  BitReader hr(p.payload, p.payload_size);
  const ItsPduHeader h = DecodeItsPduHeader(hr);
  if (h.message_id != want) {
    r.reason = SignalRejectReason::kWrongMessageId;
    r.detail = "messageID " + std::to_string(h.message_id) + " on BTP port " +
               std::to_string(p.destination_port);
    return r;
  }
  if (h.protocol_version != kMapemProtocolVersion) {
    r.reason = SignalRejectReason::kWrongVersion;
    r.detail = "protocolVersion " + std::to_string(h.protocol_version);
    return r;
  }
  if (want == kMessageIdMapem) {
    map_ = DecodeMapem(p.payload, p.payload_size);
    r.message_id = want;
    return r;
  }
  const Spatem s = DecodeSpatem(p.payload, p.payload_size);
  for (const IntersectionState& is : s.spat.intersections) {
    if (!is.moy || !is.time_stamp || *is.time_stamp >= 61000) continue;
    const int64_t d = MsFromNow(*is.moy, *is.time_stamp, now_utc_us);
    if (d > config_.max_future_ms) {
      r.reason = SignalRejectReason::kFuture;
      r.detail = std::to_string(d) + " ms ahead of the receiver clock";
      return r;
    }
    if (-d > config_.max_age_ms) {
      r.reason = SignalRejectReason::kStale;
      r.detail = std::to_string(-d) + " ms old";
      return r;
    }
  }
  for (SignalGroupState& g : PredictSignalPhases(s.spat, now_utc_us, t_s)) {
    const std::pair<int, int> key{g.intersection_id, g.group};
    if (groups_.size() >= config_.max_groups && !groups_.count(key)) continue;
    groups_[key] = std::move(g);
  }
  r.message_id = want;
  return r;
}

std::vector<SignalGroupState> SignalReceiver::Latest() const {
  std::vector<SignalGroupState> out;
  out.reserve(groups_.size());
  for (const auto& [key, g] : groups_) out.push_back(g);
  return out;
}

}  // namespace p2cws::v2x
