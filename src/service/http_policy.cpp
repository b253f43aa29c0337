#include "service/http_policy.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "core/error.h"

namespace p2cws::service {
namespace {

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// "name[:port]" / "[v6][:port]" -> lower-case name (brackets kept, one trailing dot dropped)
// and port (-1: none). False when malformed.
bool SplitHostPort(std::string_view s, std::string* name, int* port) {
  *port = -1;
  std::string_view rest;
  if (!s.empty() && s[0] == '[') {
    const size_t close = s.find(']');
    if (close == std::string_view::npos) return false;
    *name = Lower(s.substr(0, close + 1));
    rest = s.substr(close + 1);
  } else {
    const size_t colon = s.find(':');
    *name = Lower(s.substr(0, colon));
    rest = colon == std::string_view::npos ? std::string_view() : s.substr(colon);
    if (!name->empty() && name->back() == '.') name->pop_back();
    if (name->find_first_of(" \t/\\@[]") != std::string::npos) return false;
  }
  if (name->empty() || name->size() > 255) return false;
  if (rest.empty()) return true;
  if (rest[0] != ':' || rest.size() < 2 || rest.size() > 6) return false;
  int p = 0;
  for (char c : rest.substr(1)) {
    if (c < '0' || c > '9') return false;
    p = p * 10 + (c - '0');
  }
  *port = p;
  return true;
}

bool IsTokenChar(char c) {  // RFC 6750 §2.1 b64token
  return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("-._~+/=", c) != nullptr;
}

std::string NewToken(const std::string& path) {
  unsigned char raw[32];
  FILE* f = std::fopen("/dev/urandom", "rb");
  const bool ok = f && std::fread(raw, 1, sizeof raw, f) == sizeof raw;
  if (f) std::fclose(f);
  if (!ok) throw core::Error(path + ": cannot read 32 random bytes from /dev/urandom");
  static const char* hex = "0123456789abcdef";
  std::string t;
  for (unsigned char b : raw) {
    t += hex[b >> 4];
    t += hex[b & 15];
  }
  return t;
}

void CreateTokenFile(const std::string& path, const std::string& token) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(path).parent_path();
  std::error_code ec;
  if (!dir.empty() && !fs::exists(dir, ec)) {
    fs::create_directories(dir, ec);
    if (ec) throw core::Error(path + ": cannot create its directory: " + ec.message());
    fs::permissions(dir, fs::perms::owner_all, ec);
  }
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
  if (fd < 0) throw core::Error(path + ": cannot create: " + std::strerror(errno));
  const std::string line = token + "\n";
  const bool ok = ::write(fd, line.data(), line.size()) == static_cast<ssize_t>(line.size()) &&
                  ::fsync(fd) == 0;
  const int err = errno;
  if (::close(fd) != 0 || !ok) {
    ::unlink(path.c_str());
    throw core::Error(path + ": cannot write: " + std::strerror(err));
  }
}

}  // namespace

std::vector<std::string> AllowedHosts(const std::string& bind,
                                      const std::vector<std::string>& configured) {
  std::vector<std::string> out;
  if (bind != "0.0.0.0" && bind != "::" && bind != "[::]" && !bind.empty()) {
    out.push_back(bind.find(':') != std::string::npos && bind[0] != '[' ? "[" + bind + "]" : bind);
  }
  for (const char* h : {"localhost", "127.0.0.1", "[::1]"}) out.emplace_back(h);
  out.insert(out.end(), configured.begin(), configured.end());
  return out;
}

bool HostAllowed(std::string_view host, const std::vector<std::string>& allowed, int port) {
  std::string name;
  int p;
  if (!SplitHostPort(host, &name, &p)) return false;
  for (const auto& a : allowed) {
    std::string an;
    int ap;
    if (!SplitHostPort(a, &an, &ap) || an != name) continue;
    if (ap >= 0 ? p == ap : (p < 0 || p == port)) return true;
  }
  return false;
}

bool OriginAllowed(std::string_view origin, const std::vector<std::string>& allowed, int port) {
  for (std::string_view scheme : {"http://", "https://"}) {
    if (origin.size() > scheme.size() && Lower(origin.substr(0, scheme.size())) == scheme) {
      const std::string_view host = origin.substr(scheme.size());
      if (host.find('/') != std::string_view::npos) return false;  // an origin has no path
      return HostAllowed(host, allowed, port);
    }
  }
  return false;
}

bool IsJsonContentType(std::string_view content_type) {
  std::string t = Lower(content_type.substr(0, content_type.find(';')));
  t.erase(0, t.find_first_not_of(" \t"));
  t.erase(t.find_last_not_of(" \t") + 1);
  return t == "application/json";
}

std::string BearerToken(std::string_view authorization) {
  const size_t sp = authorization.find(' ');
  if (sp == std::string_view::npos || Lower(authorization.substr(0, sp)) != "bearer") return "";
  std::string_view t = authorization.substr(sp + 1);
  while (!t.empty() && t.front() == ' ') t.remove_prefix(1);
  while (!t.empty() && t.back() == ' ') t.remove_suffix(1);
  return std::string(t);
}

bool TokensEqual(std::string_view a, std::string_view b) {
  const size_t n = std::max(a.size(), b.size());
  unsigned diff = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? a[i] : 0, y = i < b.size() ? b[i] : 0;
    diff |= x ^ y;
  }
  return diff == 0 && !a.empty();
}

std::string LoadOrCreateToken(const std::string& path, bool* created) {
  *created = false;
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno != ENOENT) throw core::Error(path + ": " + std::strerror(errno));
    std::string token = NewToken(path);
    CreateTokenFile(path, token);
    *created = true;
    return token;
  }
  if (!S_ISREG(st.st_mode)) throw core::Error(path + ": not a regular file");
  if ((st.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    throw core::Error(path + ": readable or writable by group or others (mode " + mode +
                      "); chmod 600 it");
  }
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw core::Error(path + ": cannot read: " + std::strerror(errno));
  char buf[512];
  const size_t n = std::fread(buf, 1, sizeof buf, f);
  std::fclose(f);
  std::string t(buf, n);
  t.erase(t.find_last_not_of(" \t\r\n") + 1);
  t.erase(0, t.find_first_not_of(" \t\r\n"));
  if (t.size() < 16 || t.size() > 256 || !std::all_of(t.begin(), t.end(), IsTokenChar)) {
    throw core::Error(path +
                      ": not a token (one line of 16 to 256 characters A-Z a-z 0-9 - . _ "
                      "~ + / =)");
  }
  return t;
}

}  // namespace p2cws::service
