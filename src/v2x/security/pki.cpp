#include "v2x/security/pki.h"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "core/error.h"
#include "v2x/its_time.h"
#include "v2x/security/coer.h"

namespace p2cws::v2x::sec {

namespace {

int64_t SystemUtcUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Duration as hours when it fits Uint16, else years (1609.2 Duration).
void SetDuration(Certificate& c, int64_t hours) {
  if (hours <= 0xFFFF) {
    c.duration_choice = 4;
    c.duration_value = static_cast<uint16_t>(hours);
  } else {
    c.duration_choice = 6;
    c.duration_value = static_cast<uint16_t>((hours * 3600 + 31556951) / 31556952);
  }
}

void Sign(Certificate& c, const P256Key& issuer_key, const Bytes* issuer_cert) {
  c.tbs_encoding = EncodeToBeSignedCertificate(c);
  c.signature = issuer_key.Sign(SignatureInput(c.tbs_encoding, issuer_cert));
  c.has_signature = true;
  c.encoding = EncodeCertificate(c);
}

void WriteFile(const std::string& path, const Bytes& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  if (!out) throw core::Error(path + ": cannot write");
}

PsidSsp Perm(uint64_t psid, Bytes ssp = {}) {
  PsidSsp p;
  p.psid = psid;
  p.has_ssp = !ssp.empty();
  p.ssp = std::move(ssp);
  return p;
}

bool SameKey(const EccP256Point& a, const EccP256Point& b) {
  if (a.x != b.x) return false;
  auto parity = [](const EccP256Point& p) { return p.form == 4 ? (p.y[31] & 1) + 2u : p.form; };
  return parity(a) == parity(b);
}

std::string ValidityText(const Certificate& c) {
  return Time32ToIso(c.start_time32) + " .. " + Time32ToIso(c.EndTime32());
}

}  // namespace

std::string Time32ToIso(int64_t time32) {
  const int64_t utc_us = UtcUsFromTimestampIts(time32 * 1000);
  const std::time_t t = static_cast<std::time_t>(utc_us / 1000000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

TestPkiRegion ParseTestPkiRegion(const std::string& text) {
  TestPkiRegion r;
  char c1 = 0, c2 = 0;
  std::istringstream in(text);
  if (!(in >> r.lat_deg >> c1 >> r.lon_deg >> c2 >> r.radius_m) || c1 != ',' || c2 != ',' ||
      !(in >> std::ws).eof())
    throw core::Error("--region '" + text + "': expected LAT,LON,RADIUS_M");
  if (!(std::fabs(r.lat_deg) <= 90) || !(std::fabs(r.lon_deg) <= 180))
    throw core::Error("--region '" + text + "': latitude/longitude out of range");
  if (!(r.radius_m >= 1 && r.radius_m <= 65535))
    throw core::Error("--region '" + text + "': radius must be 1..65535 m");
  return r;
}

std::vector<uint64_t> ParseItsAids(const std::string& text) {
  std::vector<uint64_t> out;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    uint64_t v = 0;
    std::istringstream one(item);
    if (!(one >> v) || !(one >> std::ws).eof())
      throw core::Error("--its-aids '" + text + "': '" + item + "' is not a number");
    if (v != kPsidCam && v != kPsidDenm && v != kPsidCpm && v != kPsidSpatem && v != kPsidMapem)
      throw core::Error("--its-aids '" + text + "': " + item +
                        " is none of 36 (CA), 37 (DEN), 639 (CP), 137 (TLM), 138 (GLI)");
    if (std::find(out.begin(), out.end(), v) != out.end())
      throw core::Error("--its-aids '" + text + "': " + item + " is given twice");
    out.push_back(v);
  }
  if (out.empty()) throw core::Error("--its-aids '" + text + "': no ITS-AID");
  return out;
}

TestPkiResult CreateTestPki(const TestPkiOptions& o) {
  if (o.out_dir.empty()) throw core::Error("pki init: --out is required");
  if (o.at_its_aids.empty()) throw core::Error("pki init: the AT needs at least one ITS-AID");
  if (o.valid_days < 1 || o.valid_days > 2730)
    throw core::Error("pki init: --valid-days must be 1..2730");
  std::error_code ec;
  std::filesystem::create_directories(o.out_dir, ec);
  if (ec) throw core::Error(o.out_dir + ": cannot create the folder: " + ec.message());
  const int64_t now = o.now_utc_us != 0 ? o.now_utc_us : SystemUtcUs();
  const uint32_t start = Time32FromUtcUs(now);
  const int64_t at_hours = 24LL * o.valid_days;

  std::optional<GeographicRegion> region;
  if (o.region) {
    GeographicRegion g;
    g.kind = GeographicRegion::Kind::kCircular;
    g.center.latitude = static_cast<int32_t>(std::lround(o.region->lat_deg * 1e7));
    g.center.longitude = static_cast<int32_t>(std::lround(o.region->lon_deg * 1e7));
    g.radius_m = static_cast<uint16_t>(std::lround(o.region->radius_m));
    region = g;
  }

  const P256Key root_key = P256Key::Generate(), aa_key = P256Key::Generate(),
                at_key = P256Key::Generate();

  Certificate root;
  root.issuer_self = true;
  root.name = "P2CWS test root CA";
  root.start_time32 = start;
  SetDuration(root, 4 * at_hours);
  root.app_permissions = {Perm(kPsidCrl), Perm(kPsidCtl)};
  root.has_issue_permissions = true;
  root.issue_all = true;
  root.min_chain_length = 2;  // root -> AA -> AT
  root.verification_key = root_key.PublicPoint();
  Sign(root, root_key, nullptr);

  Certificate aa;
  aa.issuer_digest = HashedId8Of(root.encoding);
  aa.name = "P2CWS test AA";
  aa.start_time32 = start;
  SetDuration(aa, 2 * at_hours);
  aa.region = region;
  aa.app_permissions = {Perm(kPsidCertRequest)};
  aa.has_issue_permissions = true;
  aa.issue_psids = {kPsidCam, kPsidDenm, kPsidCpm, kPsidSpatem, kPsidMapem};
  aa.verification_key = aa_key.PublicPoint();
  Sign(aa, root_key, &root.encoding);

  Certificate at;
  at.issuer_digest = HashedId8Of(aa.encoding);
  at.start_time32 = start;
  SetDuration(at, at_hours);
  at.region = region;
  // SSPs: version 1, then the permission bitmap. CA (EN 302 637-2): no special-vehicle
  // containers; DEN (EN 302 637-3): every cause code; CP (TS 103 324), TLM and GLI
  // (TS 103 301): version only (their SSP bits are not interpreted here).
  for (const uint64_t aid : o.at_its_aids) {
    if (aid == kPsidCam) {
      at.app_permissions.push_back(Perm(kPsidCam, {0x01, 0x00, 0x00}));
    } else if (aid == kPsidDenm) {
      at.app_permissions.push_back(Perm(kPsidDenm, {0x01, 0xFF, 0xFF, 0xFF}));
    } else {
      at.app_permissions.push_back(Perm(aid, {0x01}));
    }
  }
  at.verification_key = at_key.PublicPoint();
  Sign(at, aa_key, &aa.encoding);

  namespace fs = std::filesystem;
  const fs::path d(o.out_dir);
  WriteFile((d / "root.cert").string(), root.encoding);
  WriteFile((d / "aa.cert").string(), aa.encoding);
  WriteFile((d / "at.cert").string(), at.encoding);
  root_key.SavePem((d / "root.key").string());
  aa_key.SavePem((d / "aa.key").string());
  at_key.SavePem((d / "at.key").string());

  TestPkiResult r;
  r.dir = o.out_dir;
  r.root_id = HashedId8Of(root.encoding);
  r.aa_id = HashedId8Of(aa.encoding);
  r.at_id = HashedId8Of(at.encoding);
  r.at_start_time32 = at.start_time32;
  r.at_end_time32 = at.EndTime32();
  return r;
}

SecurityFiles SecurityFilesInDir(const std::string& dir) {
  namespace fs = std::filesystem;
  SecurityFiles f;
  f.certificate = (fs::path(dir) / "at.cert").string();
  f.key = (fs::path(dir) / "at.key").string();
  f.trust = {(fs::path(dir) / "root.cert").string(), (fs::path(dir) / "aa.cert").string()};
  return f;
}

Certificate LoadCertificateFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::Error(path + ": cannot open the certificate file");
  const Bytes b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (b.empty()) throw core::Error(path + ": empty certificate file");
  try {
    return ParseCertificate(b);
  } catch (const CoerError& e) {
    throw core::Error(path + ": not a COER EtsiTs103097Certificate: " + e.what());
  }
}

void CheckKeyFilePermissions(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw core::Error(path + ": cannot read the key file");
  if (!S_ISREG(st.st_mode)) throw core::Error(path + ": the key is not a regular file");
  if (st.st_mode & S_IRWXO) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    throw core::Error(path + ": the private key is accessible to other users (mode " + mode +
                      "); chmod 600 it");
  }
}

const char* ChainStatusName(ChainStatus s) {
  switch (s) {
    case ChainStatus::kOk:
      return "ok";
    case ChainStatus::kUnknownIssuer:
      return "unknown_issuer";
    case ChainStatus::kBadSignature:
      return "bad_certificate_signature";
    case ChainStatus::kExpired:
      return "certificate_expired";
    case ChainStatus::kNotYetValid:
      return "certificate_not_yet_valid";
    case ChainStatus::kNotPermitted:
      return "issuer_not_permitted";
  }
  return "?";
}

TrustStore::TrustStore(std::vector<Certificate> anchors, size_t cache_capacity)
    : capacity_(cache_capacity) {
  for (Certificate& c : anchors) {
    const HashedId8 id = HashedId8Of(c.encoding);
    anchors_.emplace(id, std::move(c));
  }
  for (const auto& [id, c] : anchors_) {
    if (!c.has_signature) throw core::Error("trust: certificate " + Hex(id) + " has no signature");
    const Certificate* issuer = nullptr;
    if (c.issuer_self) {
      issuer = &c;
    } else {
      auto it = anchors_.find(c.issuer_digest);
      if (it == anchors_.end()) continue;  // a trusted AA whose root is not listed
      issuer = &it->second;
    }
    const Bytes input = SignatureInput(c.tbs_encoding, c.issuer_self ? nullptr : &issuer->encoding);
    if (!VerifyP256(issuer->verification_key, input, c.signature))
      throw core::Error("trust: certificate " + Hex(id) + ": signature does not verify");
  }
}

ChainStatus TrustStore::CheckChain(const Certificate& c, int64_t now, std::string* detail) const {
  auto fail = [&](ChainStatus s, const std::string& d) {
    if (detail) *detail = d;
    return s;
  };
  auto valid = [&](const Certificate& x, const std::string& who) -> std::optional<ChainStatus> {
    if (now < x.start_time32)
      return fail(ChainStatus::kNotYetValid, who + " valid from " + Time32ToIso(x.start_time32));
    if (now >= x.EndTime32())
      return fail(ChainStatus::kExpired, who + " expired " + Time32ToIso(x.EndTime32()));
    return std::nullopt;
  };
  if (auto s = valid(c, "certificate")) return *s;
  const HashedId8 own = HashedId8Of(c.encoding);
  if (anchors_.count(own)) return ChainStatus::kOk;  // trusted as it is
  if (c.issuer_self) return fail(ChainStatus::kUnknownIssuer, "self-signed, not trusted");
  auto it = anchors_.find(c.issuer_digest);
  if (it == anchors_.end())
    return fail(ChainStatus::kUnknownIssuer, "issuer " + Hex(c.issuer_digest) + " not trusted");
  const Certificate& issuer = it->second;
  if (auto s = valid(issuer, "issuer")) return *s;
  if (!issuer.has_issue_permissions)
    return fail(ChainStatus::kNotPermitted, "issuer has no certIssuePermissions");
  if (!issuer.issue_all) {
    for (const PsidSsp& p : c.app_permissions) {
      bool ok = false;
      for (uint64_t q : issuer.issue_psids) ok = ok || q == p.psid;
      if (!ok)
        return fail(ChainStatus::kNotPermitted,
                    "issuer may not grant ITS-AID " + std::to_string(p.psid));
    }
  }
  if (!c.has_signature ||
      !VerifyP256(issuer.verification_key, SignatureInput(c.tbs_encoding, &issuer.encoding),
                  c.signature))
    return fail(ChainStatus::kBadSignature, "certificate signature does not verify");
  return ChainStatus::kOk;
}

void TrustStore::Learn(const Certificate& c) {
  const HashedId8 id = HashedId8Of(c.encoding);
  if (cache_.count(id) || capacity_ == 0) return;
  while (cache_.size() >= capacity_) {
    if (!anchors_.count(order_.front())) keys_.erase(order_.front());
    cache_.erase(order_.front());
    order_.pop_front();
    ++evicted_;
  }
  cache_.emplace(id, c);
  order_.push_back(id);
}

std::shared_ptr<const P256PublicKey> TrustStore::Key(const HashedId8& id) {
  auto k = keys_.find(id);
  if (k != keys_.end()) return k->second;
  const Certificate* c = Find(id);
  if (!c) return nullptr;
  auto key = P256PublicKey::FromPoint(c->verification_key);
  if (key) keys_.emplace(id, key);
  return key;
}

const Certificate* TrustStore::Find(const HashedId8& id) const {
  auto it = cache_.find(id);
  if (it != cache_.end()) return &it->second;
  auto a = anchors_.find(id);
  return a == anchors_.end() ? nullptr : &a->second;
}

Credentials Credentials::Load(const SecurityFiles& files, int64_t now_utc_us,
                              const std::vector<uint64_t>& required_psids) {
  Credentials cr;
  cr.files = files;
  if (files.certificate.empty()) throw core::Error("security: no certificate file given");
  if (files.key.empty()) throw core::Error("security: no key file given");
  if (files.trust.empty()) throw core::Error("security: empty trust list");
  cr.at = LoadCertificateFile(files.certificate);
  cr.at_id = HashedId8Of(cr.at.encoding);
  for (const std::string& t : files.trust) cr.trust.push_back(LoadCertificateFile(t));
  CheckKeyFilePermissions(files.key);
  cr.key = P256Key::LoadPem(files.key);
  if (!SameKey(cr.key.PublicPoint(), cr.at.verification_key))
    throw core::Error(files.key + ": the private key does not match the certificate " +
                      files.certificate);
  const int64_t now = Time32FromUtcUs(now_utc_us);
  if (now < cr.at.start_time32)
    throw core::Error(files.certificate + ": the certificate is not valid yet (" +
                      ValidityText(cr.at) + ")");
  if (now >= cr.at.EndTime32())
    throw core::Error(files.certificate + ": the certificate expired (" + ValidityText(cr.at) +
                      ")");
  if (cr.at.issuer_self)
    throw core::Error(files.certificate + ": self-signed, not an authorization ticket");
  // The trust list must hold the issuer, and the issuer's issuer unless the issuer is a root.
  std::string listed;
  for (size_t i = 0; i < cr.trust.size(); ++i)
    listed += (i ? ", " : "") + files.trust[i] + " = " + Hex(HashedId8Of(cr.trust[i].encoding));
  auto find = [&](const HashedId8& id) -> int {
    for (size_t i = 0; i < cr.trust.size(); ++i)
      if (HashedId8Of(cr.trust[i].encoding) == id) return static_cast<int>(i);
    return -1;
  };
  const int issuer = find(cr.at.issuer_digest);
  if (issuer < 0)
    throw core::Error(files.certificate + ": its issuer " + Hex(cr.at.issuer_digest) +
                      " is not in the trust list (" + listed + ")");
  const Certificate& aa = cr.trust[issuer];
  if (!aa.issuer_self && find(aa.issuer_digest) < 0)
    throw core::Error(files.trust[issuer] + ": its issuer " + Hex(aa.issuer_digest) +
                      " is not in the trust list (" + listed + ")");
  std::unique_ptr<TrustStore> store;
  try {
    store = std::make_unique<TrustStore>(cr.trust);
  } catch (const core::Error& e) {
    throw core::Error("security: trust list (" + listed + "): " + e.what());
  }
  std::string why;
  if (store->CheckChain(cr.at, now, &why) != ChainStatus::kOk)
    throw core::Error(files.certificate + ": does not chain to the trust list: " + why);
  for (uint64_t psid : required_psids)
    if (!cr.at.Permission(psid))
      throw core::Error(files.certificate + ": no permission for ITS-AID " + std::to_string(psid));
  return cr;
}

}  // namespace p2cws::v2x::sec
