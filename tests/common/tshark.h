// Decoding pcaps with Wireshark's dissectors (Debian package `tshark`) for V2X interoperability
// tests: an implementation nobody here wrote. Without tshark a test skips with a message, unless
// P2CWS_REQUIRE_DATA=1 (CI), where it fails.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace p2cws::testing {

inline std::string RunCommand(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  pclose(p);
  return out;
}

inline bool HaveTshark() {
  return RunCommand("tshark --version 2>/dev/null").find("TShark") != std::string::npos;
}

inline std::vector<std::string> SplitOn(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, sep)) out.push_back(cur);
  if (!s.empty() && s.back() == sep) out.emplace_back("");
  return out;
}

// One map per packet: field -> value (several occurrences joined by ',').
inline std::vector<std::map<std::string, std::string>> TsharkFields(
    const std::string& pcap, const std::vector<std::string>& fields) {
  std::string cmd =
      "tshark -r '" + pcap + "' -T fields -E separator='|' -E occurrence=a -E aggregator=,";
  for (const std::string& f : fields) cmd += " -e " + f;
  cmd += " 2>/dev/null";
  std::vector<std::map<std::string, std::string>> rows;
  for (const std::string& line : SplitOn(RunCommand(cmd), '\n')) {
    if (line.empty()) continue;
    const std::vector<std::string> cols = SplitOn(line, '|');
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < fields.size(); ++i) row[fields[i]] = i < cols.size() ? cols[i] : "";
    rows.push_back(row);
  }
  return rows;
}

}  // namespace p2cws::testing

#define P2CWS_REQUIRE_TSHARK()                                                               \
  do {                                                                                       \
    if (!p2cws::testing::HaveTshark()) {                                                     \
      const char* req = std::getenv("P2CWS_REQUIRE_DATA");                                   \
      if (req && std::string(req) == "1") FAIL() << "tshark missing (P2CWS_REQUIRE_DATA=1)"; \
      GTEST_SKIP() << "tshark not installed (Debian package tshark; scripts/setup.sh "       \
                      "installs it): interoperability not checked";                          \
    }                                                                                        \
  } while (0)
