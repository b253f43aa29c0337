// Who may talk to the dashboard (docs/SERVICE.md, "Who may call what"): the Host allow-list
// applied to every request (a browser that was DNS-rebound to the unit sends the attacker's
// name), the Origin and Content-Type checks of state-changing requests (a page on another
// origin can POST text/plain without a CORS preflight, never application/json), and the bearer
// token (RFC 6750) they need, kept in a file of mode 0600.
//
// Contract
//   Inputs : request header values as received; the allow-list as configured.
//   Outputs: yes / no; LoadOrCreateToken returns the token (never logged).
//   Errors : LoadOrCreateToken throws core::Error naming the file (unreadable, accessible by
//            group or others, not a regular file, not a token). Nothing else throws.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace p2cws::service {

// The names the dashboard answers to: `bind` (unless a wildcard address), localhost,
// 127.0.0.1, [::1], then `configured` (entries as "name" or "name:port", IPv6 as "[addr]").
std::vector<std::string> AllowedHosts(const std::string& bind,
                                      const std::vector<std::string>& configured);

// A Host header value (RFC 9110 §7.2: host [":" port]) that names this unit: an entry of
// `allowed` without a port matches that name with no port or with `port`; an entry with a port
// matches exactly. Names compare case-insensitively, one trailing dot ignored.
bool HostAllowed(std::string_view host, const std::vector<std::string>& allowed, int port);

// An Origin header value (RFC 6454 §7: scheme "://" host [":" port]) with http or https and a
// host that HostAllowed accepts. "null" and anything else: false.
bool OriginAllowed(std::string_view origin, const std::vector<std::string>& allowed, int port);

// Content-Type application/json, parameters (charset) allowed (RFC 9110 §8.3).
bool IsJsonContentType(std::string_view content_type);

// The token of an "Authorization: Bearer <token>" header, or "" (RFC 6750 §2.1).
std::string BearerToken(std::string_view authorization);

// Equal, in time independent of where they differ.
bool TokensEqual(std::string_view a, std::string_view b);

// The token in `path`: a regular file not accessible by group or others, holding one token of
// at least 16 characters of RFC 6750's b64token set. When `path` does not exist it is created
// (its directory too, mode 0700) with 32 random bytes from /dev/urandom as hex, mode 0600;
// `*created` tells which.
std::string LoadOrCreateToken(const std::string& path, bool* created);

}  // namespace p2cws::service
