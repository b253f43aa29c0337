#include "v2x/security/ieee1609.h"

#include <cmath>

#include "v2x/its_time.h"
#include "v2x/security/coer.h"

namespace p2cws::v2x::sec {

namespace {

constexpr uint8_t kProtocolVersion = 3;
constexpr int kMaxNesting = 4;  // Ieee1609Dot2Data inside Ieee1609Dot2Data

void WritePoint(CoerWriter& w, const EccP256Point& p) {
  w.Tag(p.form);
  if (p.form == 1) return;  // fill NULL
  w.Fixed(p.x.data(), 32);
  if (p.form == 4) w.Fixed(p.y.data(), 32);
}

EccP256Point ReadPoint(CoerReader& r, const char* what) {
  EccP256Point p;
  p.form = r.Tag(what);
  if (p.form > 4)
    throw CoerError(std::string(what) + ": EccP256CurvePoint alternative " +
                    std::to_string(p.form));
  if (p.form == 1) return p;
  const uint8_t* x = r.Fixed(32, what);
  std::copy(x, x + 32, p.x.begin());
  if (p.form == 4) {
    const uint8_t* y = r.Fixed(32, what);
    std::copy(y, y + 32, p.y.begin());
  }
  return p;
}

void WriteSignature(CoerWriter& w, const EcdsaP256Signature& s) {
  w.Tag(0);  // ecdsaNistP256Signature
  WritePoint(w, s.r);
  w.Fixed(s.s.data(), 32);
}

EcdsaP256Signature ReadSignature(CoerReader& r) {
  const unsigned tag = r.Tag("Signature");
  if (tag != 0) {
    throw CoerError("Signature: alternative " + std::to_string(tag) +
                    " (only ecdsaNistP256Signature is supported)");
  }
  EcdsaP256Signature s;
  s.r = ReadPoint(r, "EcdsaP256Signature.rSig");
  if (s.r.form == 1 || s.r.form == 4)
    throw CoerError("EcdsaP256Signature.rSig: must be x-only or compressed");
  const uint8_t* sp = r.Fixed(32, "EcdsaP256Signature.sSig");
  std::copy(sp, sp + 32, s.s.begin());
  return s;
}

void WritePsidSsp(CoerWriter& w, const PsidSsp& p) {
  w.Preamble({p.has_ssp});
  w.UnsignedInteger(p.psid);
  if (!p.has_ssp) return;
  if (p.bitmap) {
    if (p.ssp.size() > 31) throw CoerError("BitmapSsp longer than 31 octets");
    w.Tag(1);  // bitmapSsp: an extension alternative, so an open type
    CoerWriter inner;
    inner.OctetString(p.ssp);
    w.OpenType(inner.bytes());
  } else {
    w.Tag(0);  // opaque
    w.OctetString(p.ssp);
  }
}

PsidSsp ReadPsidSsp(CoerReader& r) {
  PsidSsp p;
  p.has_ssp = r.Preamble(1, "PsidSsp") != 0;
  p.psid = r.UnsignedInteger("PsidSsp.psid");
  if (!p.has_ssp) return p;
  const unsigned tag = r.Tag("ServiceSpecificPermissions");
  if (tag == 0) {
    p.bitmap = false;
    p.ssp = r.OctetString("ServiceSpecificPermissions.opaque");
  } else if (tag == 1) {
    const size_t n = r.Length("ServiceSpecificPermissions.bitmapSsp");
    CoerReader inner(r.Fixed(n, "ServiceSpecificPermissions.bitmapSsp"), n);
    p.ssp = inner.OctetString("BitmapSsp", 0, 31);
    inner.ExpectEnd("BitmapSsp");
  } else {
    r.SkipOpenType("ServiceSpecificPermissions extension");  // unknown: kept as no SSP
    p.has_ssp = false;
  }
  return p;
}

TwoDLocation ReadTwoD(CoerReader& r, const char* what) {
  TwoDLocation l;
  l.latitude = r.I32(what);
  l.longitude = r.I32(what);
  if (l.latitude < -900000000 || l.latitude > 900000001 || l.longitude < -1799999999 ||
      l.longitude > 1800000001)
    throw CoerError(std::string(what) + ": latitude/longitude out of range");
  return l;
}

GeographicRegion ReadRegion(CoerReader& r) {
  GeographicRegion g;
  const unsigned tag = r.Tag("GeographicRegion");
  switch (tag) {
    case 0:
      g.kind = GeographicRegion::Kind::kCircular;
      g.center = ReadTwoD(r, "CircularRegion.center");
      g.radius_m = r.U16("CircularRegion.radius");
      break;
    case 1: {
      g.kind = GeographicRegion::Kind::kRectangular;
      const size_t n = r.Quantity("SequenceOfRectangularRegion");
      for (size_t i = 0; i < n; ++i) {
        const TwoDLocation nw = ReadTwoD(r, "RectangularRegion.northWest");
        g.rectangles.emplace_back(nw, ReadTwoD(r, "RectangularRegion.southEast"));
      }
      break;
    }
    case 2: {
      g.kind = GeographicRegion::Kind::kPolygonal;
      const size_t n = r.Quantity("PolygonalRegion");
      if (n < 3) throw CoerError("PolygonalRegion: fewer than 3 points");
      for (size_t i = 0; i < n; ++i) g.polygon.push_back(ReadTwoD(r, "PolygonalRegion"));
      break;
    }
    case 3: {
      // SequenceOfIdentifiedRegion: each IdentifiedRegion a CHOICE of country-level forms,
      // not checked here; walked only to find the end.
      g.kind = GeographicRegion::Kind::kIdentified;
      const size_t n = r.Quantity("SequenceOfIdentifiedRegion");
      for (size_t i = 0; i < n; ++i) {
        const unsigned t = r.Tag("IdentifiedRegion");
        if (t == 0) {
          r.U16("IdentifiedRegion.countryOnly");
        } else if (t == 1) {
          r.U16("CountryAndRegions.countryOnly");
          const size_t k = r.Quantity("CountryAndRegions.regions");
          r.Fixed(k, "CountryAndRegions.regions");
        } else if (t == 2) {
          r.U16("CountryAndSubregions.country");
          const size_t k = r.Quantity("SequenceOfRegionAndSubregions");
          for (size_t j = 0; j < k; ++j) {
            r.U8("RegionAndSubregions.region");
            const size_t m = r.Quantity("RegionAndSubregions.subregions");
            for (size_t s = 0; s < m; ++s) r.U16("SequenceOfUint16");
          }
        } else {
          r.SkipOpenType("IdentifiedRegion extension");
        }
      }
      break;
    }
    default:
      r.SkipOpenType("GeographicRegion extension");
      g.kind = GeographicRegion::Kind::kIdentified;  // unknown form: not checkable
  }
  return g;
}

void ReadGroupPermissions(CoerReader& r, Certificate& c) {
  const size_t n = r.Quantity("SequenceOfPsidGroupPermissions");
  for (size_t i = 0; i < n; ++i) {
    const unsigned pre = r.Preamble(3, "PsidGroupPermissions");
    const unsigned tag = r.Tag("SubjectPermissions");
    if (tag == 0) {
      const size_t k = r.Quantity("SequenceOfPsidSspRange");
      for (size_t j = 0; j < k; ++j) {
        const bool has_range = r.Preamble(1, "PsidSspRange") != 0;
        c.issue_psids.push_back(r.UnsignedInteger("PsidSspRange.psid"));
        if (!has_range) continue;
        const unsigned rt = r.Tag("SspRange");
        if (rt == 0) {
          const size_t m = r.Quantity("SspRange.opaque");
          for (size_t s = 0; s < m; ++s) r.OctetString("SspRange.opaque");
        } else if (rt != 1) {
          r.SkipOpenType("SspRange extension");
        }
      }
    } else if (tag == 1) {
      c.issue_all = true;
    } else {
      r.SkipOpenType("SubjectPermissions extension");
    }
    int64_t min_chain = 1;
    if (pre & 4) min_chain = r.SignedInteger("PsidGroupPermissions.minChainLength");
    if (pre & 2) r.SignedInteger("PsidGroupPermissions.chainLengthRange");
    if (pre & 1) r.Fixed(1, "PsidGroupPermissions.eeType");  // BIT STRING SIZE(8)
    if (i == 0) c.min_chain_length = min_chain;
  }
  c.has_issue_permissions = true;
}

void SkipPublicEncryptionKey(CoerReader& r) {
  r.Enumerated("PublicEncryptionKey.supportedSymmAlg");
  const unsigned t = r.Tag("BasePublicEncryptionKey");
  if (t <= 1)
    ReadPoint(r, "BasePublicEncryptionKey");
  else
    r.SkipOpenType("BasePublicEncryptionKey extension");
}

}  // namespace

int64_t Time64FromUtcUs(int64_t utc_us) {
  const int64_t its_ms = TimestampItsFromUtcUs(utc_us);  // throws before 2004
  return its_ms * 1000 + ((utc_us % 1000) + 1000) % 1000;
}
uint32_t Time32FromUtcUs(int64_t utc_us) {
  return static_cast<uint32_t>(TimestampItsFromUtcUs(utc_us) / 1000);
}
int64_t UtcUsFromTime64(int64_t t) { return UtcUsFromTimestampIts(t / 1000) + t % 1000; }

uint16_t ElevationFromMetres(double m) {
  if (!std::isfinite(m)) return 0xF000;
  const long d = std::lround(m * 10);
  if (d >= 0) return static_cast<uint16_t>(d > 0xEFFF ? 0xEFFF : d);
  if (d < -4095) return 0xF001;
  return static_cast<uint16_t>(0x10000 + d);
}

bool RegionContains(const GeographicRegion& g, const TwoDLocation& p) {
  const double lat = p.latitude * 1e-7, lon = p.longitude * 1e-7;
  switch (g.kind) {
    case GeographicRegion::Kind::kCircular: {
      // Equirectangular distance: exact enough for radii up to 65 km.
      const double clat = g.center.latitude * 1e-7, clon = g.center.longitude * 1e-7;
      const double k = 3.14159265358979323846 / 180.0;
      const double dx = (lon - clon) * k * std::cos((lat + clat) * 0.5 * k) * 6371008.8;
      const double dy = (lat - clat) * k * 6371008.8;
      return std::hypot(dx, dy) <= g.radius_m;
    }
    case GeographicRegion::Kind::kRectangular:
      for (const auto& [nw, se] : g.rectangles)
        if (p.latitude <= nw.latitude && p.latitude >= se.latitude && p.longitude >= nw.longitude &&
            p.longitude <= se.longitude)
          return true;
      return false;
    case GeographicRegion::Kind::kPolygonal: {
      bool in = false;
      const size_t n = g.polygon.size();
      for (size_t i = 0, j = n - 1; i < n; j = i++) {
        const double yi = g.polygon[i].latitude, yj = g.polygon[j].latitude;
        const double xi = g.polygon[i].longitude, xj = g.polygon[j].longitude;
        if ((yi > p.latitude) != (yj > p.latitude) &&
            p.longitude < (xj - xi) * (p.latitude - yi) / (yj - yi) + xi)
          in = !in;
      }
      return in;
    }
    case GeographicRegion::Kind::kIdentified:
      return true;
  }
  return true;
}

int64_t Certificate::DurationSeconds() const {
  const int64_t v = duration_value;
  switch (duration_choice) {
    case 0:
      return v / 1000000;
    case 1:
      return v / 1000;
    case 2:
      return v;
    case 3:
      return v * 60;
    case 4:
      return v * 3600;
    case 5:
      return v * 216000;
    default:
      return v * 31556952;  // 1609.2: a year is 31 556 952 s
  }
}

const PsidSsp* Certificate::Permission(uint64_t psid) const {
  for (const PsidSsp& p : app_permissions)
    if (p.psid == psid) return &p;
  return nullptr;
}

Bytes EncodeToBeSignedCertificate(const Certificate& c) {
  CoerWriter w;
  const bool has_app = !c.app_permissions.empty();
  w.Preamble(
      {false, c.region.has_value(), false, has_app, c.has_issue_permissions, false, false, false});
  // id
  if (c.name) {
    w.Tag(1);
    w.OctetString(reinterpret_cast<const uint8_t*>(c.name->data()), c.name->size());
  } else {
    w.Tag(3);  // none
  }
  const uint8_t craca[3] = {0, 0, 0};
  w.Fixed(craca, 3);
  w.U16(0);  // crlSeries
  w.U32(c.start_time32);
  w.Tag(c.duration_choice);
  w.U16(c.duration_value);
  if (c.region) {
    if (c.region->kind != GeographicRegion::Kind::kCircular)
      throw CoerError("only circular regions are written");
    w.Tag(0);
    w.I32(c.region->center.latitude);
    w.I32(c.region->center.longitude);
    w.U16(c.region->radius_m);
  }
  if (has_app) {
    w.Quantity(c.app_permissions.size());
    for (const PsidSsp& p : c.app_permissions) WritePsidSsp(w, p);
  }
  if (c.has_issue_permissions) {
    w.Quantity(1);
    const bool min_chain = c.min_chain_length != 1;
    w.Preamble({min_chain, false, false});
    if (c.issue_all) {
      w.Tag(1);  // all NULL
    } else {
      w.Tag(0);
      w.Quantity(c.issue_psids.size());
      for (uint64_t p : c.issue_psids) {
        w.Preamble({false});
        w.UnsignedInteger(p);
      }
    }
    if (min_chain) w.SignedInteger(c.min_chain_length);
  }
  w.Tag(0);  // verificationKey
  w.Tag(0);  // ecdsaNistP256
  WritePoint(w, c.verification_key);
  return w.Take();
}

Bytes EncodeCertificate(const Certificate& c) {
  CoerWriter w;
  w.Preamble({c.has_signature});
  w.U8(kProtocolVersion);
  w.Enumerated(0);  // explicit
  if (c.issuer_self) {
    w.Tag(1);
    w.Enumerated(0);  // sha256
  } else {
    w.Tag(0);
    w.Fixed(c.issuer_digest.data(), 8);
  }
  w.Append(EncodeToBeSignedCertificate(c));
  if (c.has_signature) WriteSignature(w, c.signature);
  return w.Take();
}

namespace {
Certificate ReadCertificate(CoerReader& r) {
  Certificate c;
  const size_t begin = r.position();
  c.has_signature = r.Preamble(1, "Certificate") != 0;
  const uint8_t version = r.U8("Certificate.version");
  if (version != kProtocolVersion)
    throw CoerError("Certificate.version " + std::to_string(version) + ", expected 3");
  const unsigned type = r.Enumerated("Certificate.type");
  if (type != 0) throw CoerError("Certificate.type: only explicit certificates are supported");
  const unsigned issuer = r.Tag("IssuerIdentifier");
  if (issuer == 0) {
    const uint8_t* d = r.Fixed(8, "IssuerIdentifier.sha256AndDigest");
    std::copy(d, d + 8, c.issuer_digest.begin());
  } else if (issuer == 1) {
    c.issuer_self = true;
    if (r.Enumerated("IssuerIdentifier.self") != 0)
      throw CoerError("IssuerIdentifier.self: only sha256 is supported");
  } else {
    throw CoerError("IssuerIdentifier: alternative " + std::to_string(issuer) +
                    " (sha384 is not supported)");
  }
  const size_t tbs_begin = r.position();
  const unsigned pre = r.Preamble(8, "ToBeSignedCertificate");
  const unsigned id = r.Tag("CertificateId");
  switch (id) {
    case 0: {  // linkageData
      const bool group = r.Preamble(1, "LinkageData") != 0;
      r.U16("LinkageData.iCert");
      r.Fixed(9, "LinkageData.linkage-value");
      if (group) r.Fixed(4 + 9, "LinkageData.group-linkage-value");
      break;
    }
    case 1: {
      const Bytes n = r.OctetString("CertificateId.name", 0, 255);
      c.name = std::string(n.begin(), n.end());
      break;
    }
    case 2:
      r.OctetString("CertificateId.binaryId", 1, 64);
      break;
    case 3:
      break;
    default:
      r.SkipOpenType("CertificateId extension");
  }
  r.Fixed(3, "ToBeSignedCertificate.cracaId");
  r.U16("ToBeSignedCertificate.crlSeries");
  c.start_time32 = r.U32("ValidityPeriod.start");
  c.duration_choice = r.Tag("Duration");
  if (c.duration_choice > 6)
    throw CoerError("Duration: alternative " + std::to_string(c.duration_choice));
  c.duration_value = r.U16("Duration");
  if (pre & 0x40) c.region = ReadRegion(r);
  if (pre & 0x20) r.Fixed(1, "ToBeSignedCertificate.assuranceLevel");
  if (pre & 0x10) {
    const size_t n = r.Quantity("SequenceOfPsidSsp");
    for (size_t i = 0; i < n; ++i) c.app_permissions.push_back(ReadPsidSsp(r));
  }
  if (pre & 0x08) ReadGroupPermissions(r, c);
  if (pre & 0x04) {
    Certificate ignored;
    ReadGroupPermissions(r, ignored);  // certRequestPermissions
  }
  // 0x02 canRequestRollover: NULL, no octets
  if (pre & 0x01) SkipPublicEncryptionKey(r);
  const unsigned vki = r.Tag("VerificationKeyIndicator");
  if (vki != 0)
    throw CoerError("VerificationKeyIndicator: only verificationKey (explicit) is supported");
  const unsigned pk = r.Tag("PublicVerificationKey");
  if (pk != 0)
    throw CoerError("PublicVerificationKey: alternative " + std::to_string(pk) +
                    " (only ecdsaNistP256 is supported)");
  c.verification_key = ReadPoint(r, "PublicVerificationKey.ecdsaNistP256");
  if (c.verification_key.form < 2)
    throw CoerError("PublicVerificationKey: x-only / fill is not a key");
  if (pre & 0x80) r.SkipExtensions("ToBeSignedCertificate extensions");
  c.tbs_encoding.assign(r.data() + tbs_begin, r.data() + r.position());
  if (c.has_signature) c.signature = ReadSignature(r);
  c.encoding.assign(r.data() + begin, r.data() + r.position());
  return c;
}

void ReadHeaderInfo(CoerReader& r, SignedDataHeader& h) {
  const unsigned pre = r.Preamble(7, "HeaderInfo");
  h.psid = r.UnsignedInteger("HeaderInfo.psid");
  if (pre & 0x20) h.generation_time = r.U64("HeaderInfo.generationTime");
  if (pre & 0x10) h.expiry_time = r.U64("HeaderInfo.expiryTime");
  if (pre & 0x08) {
    SignedDataHeader::Location l;
    const TwoDLocation t = ReadTwoD(r, "HeaderInfo.generationLocation");
    l.latitude = t.latitude;
    l.longitude = t.longitude;
    l.elevation = r.U16("HeaderInfo.generationLocation.elevation");
    h.generation_location = l;
  }
  if (pre & 0x04) r.Fixed(3, "HeaderInfo.p2pcdLearningRequest");
  if (pre & 0x02) {
    const bool ext = r.Preamble(1, "MissingCrlIdentifier") != 0;
    r.Fixed(5, "MissingCrlIdentifier");
    if (ext) r.SkipExtensions("MissingCrlIdentifier extensions");
  }
  if (pre & 0x01) {
    const unsigned t = r.Tag("EncryptionKey");
    if (t == 0) {
      SkipPublicEncryptionKey(r);
    } else if (t == 1) {
      const unsigned s = r.Tag("SymmetricEncryptionKey");
      if (s == 0)
        r.Fixed(16, "SymmetricEncryptionKey.aes128Ccm");
      else
        r.SkipOpenType("SymmetricEncryptionKey extension");
    } else {
      throw CoerError("EncryptionKey: alternative " + std::to_string(t));
    }
  }
  if (pre & 0x40) r.SkipExtensions("HeaderInfo extensions");
}

Bytes ReadUnsecured(CoerReader& r, int depth) {
  if (depth > kMaxNesting) throw CoerError("Ieee1609Dot2Data nested too deeply");
  const uint8_t version = r.U8("Ieee1609Dot2Data.protocolVersion");
  if (version != kProtocolVersion)
    throw CoerError("Ieee1609Dot2Data.protocolVersion " + std::to_string(version) + ", expected 3");
  const unsigned t = r.Tag("Ieee1609Dot2Content");
  if (t != 0)
    throw CoerError("SignedDataPayload.data: content alternative " + std::to_string(t) +
                    ", expected unsecuredData");
  return r.OctetString("Ieee1609Dot2Content.unsecuredData");
}
}  // namespace

Certificate ParseCertificate(const uint8_t* data, size_t size) {
  CoerReader r(data, size);
  Certificate c = ReadCertificate(r);
  r.ExpectEnd("Certificate");
  return c;
}

Bytes EncodeUnsecuredData(const Bytes& payload) {
  CoerWriter w;
  w.U8(kProtocolVersion);
  w.Tag(0);
  w.OctetString(payload);
  return w.Take();
}

Bytes EncodeToBeSignedData(const Bytes& payload, const SignedDataHeader& h) {
  CoerWriter w;
  // SignedDataPayload: ext 0, data present, extDataHash absent.
  w.Preamble({false, true, false});
  w.Append(EncodeUnsecuredData(payload));
  // HeaderInfo: ext 0, generationTime, expiryTime, generationLocation, p2pcd, missingCrl, encKey.
  w.Preamble({false, h.generation_time.has_value(), h.expiry_time.has_value(),
              h.generation_location.has_value(), false, false, false});
  w.UnsignedInteger(h.psid);
  if (h.generation_time) w.U64(*h.generation_time);
  if (h.expiry_time) w.U64(*h.expiry_time);
  if (h.generation_location) {
    w.I32(h.generation_location->latitude);
    w.I32(h.generation_location->longitude);
    w.U16(h.generation_location->elevation);
  }
  return w.Take();
}

Bytes EncodeSignedData(const Bytes& tbs, SignedData::Signer signer, const HashedId8& digest,
                       const Bytes& certificate, const EcdsaP256Signature& signature) {
  CoerWriter w;
  w.U8(kProtocolVersion);
  w.Tag(1);         // signedData
  w.Enumerated(0);  // hashId sha256
  w.Append(tbs);
  switch (signer) {
    case SignedData::Signer::kDigest:
      w.Tag(0);
      w.Fixed(digest.data(), 8);
      break;
    case SignedData::Signer::kCertificate:
      w.Tag(1);
      w.Quantity(1);
      w.Append(certificate);
      break;
    case SignedData::Signer::kSelf:
      w.Tag(2);
      break;
  }
  WriteSignature(w, signature);
  return w.Take();
}

SignedData ParseSignedData(const uint8_t* data, size_t size) {
  CoerReader r(data, size);
  SignedData s;
  const uint8_t version = r.U8("Ieee1609Dot2Data.protocolVersion");
  if (version != kProtocolVersion)
    throw CoerError("Ieee1609Dot2Data.protocolVersion " + std::to_string(version) + ", expected 3");
  const unsigned content = r.Tag("Ieee1609Dot2Content");
  if (content != 1)
    throw CoerError(content == 0 ? std::string("Ieee1609Dot2Content: unsecuredData, not signed")
                                 : "Ieee1609Dot2Content: alternative " + std::to_string(content) +
                                       " (not signedData)");
  if (r.Enumerated("SignedData.hashId") != 0)
    throw CoerError("SignedData.hashId: only sha256 is supported");
  const size_t tbs_begin = r.position();
  const unsigned pre = r.Preamble(3, "SignedDataPayload");
  if (!(pre & 2)) throw CoerError("SignedDataPayload: no data (external data hash only)");
  s.payload = ReadUnsecured(r, 1);
  if (pre & 1) {
    const unsigned t = r.Tag("HashedData");
    if (t == 0)
      r.Fixed(32, "HashedData.sha256HashedData");
    else
      r.SkipOpenType("HashedData extension");
  }
  if (pre & 4) r.SkipExtensions("SignedDataPayload extensions");
  ReadHeaderInfo(r, s.header);
  s.tbs_encoding.assign(r.data() + tbs_begin, r.data() + r.position());
  const unsigned signer = r.Tag("SignerIdentifier");
  if (signer == 0) {
    s.signer = SignedData::Signer::kDigest;
    const uint8_t* d = r.Fixed(8, "SignerIdentifier.digest");
    std::copy(d, d + 8, s.signer_digest.begin());
  } else if (signer == 1) {
    s.signer = SignedData::Signer::kCertificate;
    const size_t n = r.Quantity("SignerIdentifier.certificate");
    if (n == 0) throw CoerError("SignerIdentifier.certificate: empty");
    for (size_t i = 0; i < n; ++i) s.signer_certificates.push_back(ReadCertificate(r));
  } else if (signer == 2) {
    s.signer = SignedData::Signer::kSelf;
  } else {
    throw CoerError("SignerIdentifier: alternative " + std::to_string(signer));
  }
  s.signature = ReadSignature(r);
  r.ExpectEnd("Ieee1609Dot2Data");
  return s;
}

}  // namespace p2cws::v2x::sec
