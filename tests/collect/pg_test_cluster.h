// A throwaway PostgreSQL server for tests: initdb into a temp folder, pg_ctl start / stop on a
// free loopback port (socket in the same folder), trust authentication, fsync off. initdb refuses
// to run as root, so as root the server is created and run as `nobody` (runuser).
//
// Binaries: $P2CWS_PG_BINDIR, else the newest /usr/lib/postgresql/<N>/bin (Debian `postgresql`,
// scripts/setup.sh). PgBinDir() is "" when there are none (the tests skip or, with
// P2CWS_REQUIRE_DATA=1, fail).
#pragma once

#include <libpq-fe.h>
#include <pwd.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/mqtt_test_util.h"

namespace p2cws::testing {

inline std::string PgBinDir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("P2CWS_PG_BINDIR"); env != nullptr && *env != '\0') {
    return fs::exists(fs::path(env) / "initdb") ? std::string(env) : std::string();
  }
  std::string best;
  int best_version = -1;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/usr/lib/postgresql", ec)) {
    const int v = std::atoi(e.path().filename().c_str());
    if (v > best_version && fs::exists(e.path() / "bin" / "initdb") &&
        fs::exists(e.path() / "bin" / "pg_ctl")) {
      best_version = v;
      best = (e.path() / "bin").string();
    }
  }
  return best;
}

inline bool HaveMosquitto() { return std::system("command -v mosquitto >/dev/null 2>&1") == 0; }

class PgCluster {
 public:
  PgCluster() : bin_(PgBinDir()), port_(FreeLoopbackPort()) {
    char tmpl[] = "/tmp/p2cws-pg-XXXXXX";
    dir_ = mkdtemp(tmpl) != nullptr ? tmpl : "";
    if (bin_.empty() || dir_.empty()) return;
    chmod(dir_.c_str(), 0755);
    if (geteuid() == 0) {
      const passwd* pw = getpwnam("nobody");
      if (pw == nullptr || chown(dir_.c_str(), pw->pw_uid, pw->pw_gid) != 0) return;
      as_user_ = "runuser -u nobody -- ";
    }
    initialised_ =
        Run(as_user_ + "'" + bin_ + "/initdb' -D '" + dir_ + "/data' -U postgres " +
            "--auth=trust -E UTF8 --locale=C.UTF-8 --no-sync > '" + dir_ + "/initdb.log' 2>&1");
  }
  ~PgCluster() {
    Stop(/*immediate=*/true);
    std::error_code ec;
    if (!dir_.empty()) std::filesystem::remove_all(dir_, ec);
  }
  PgCluster(const PgCluster&) = delete;
  PgCluster& operator=(const PgCluster&) = delete;

  bool initialised() const { return initialised_; }
  const std::string& dir() const { return dir_; }
  int port() const { return port_; }
  std::string uri() const {
    return "postgresql://postgres@127.0.0.1:" + std::to_string(port_) + "/postgres";
  }

  // Starts (or restarts) the server on the same port; true once it accepts connections.
  bool Start() {
    running_ = Run(as_user_ + "'" + bin_ + "/pg_ctl' -D '" + dir_ + "/data' -l '" + dir_ +
                   "/server.log' -w -t 30 -o \"-p " + std::to_string(port_) + " -k '" + dir_ +
                   "' -c listen_addresses=127.0.0.1 -c fsync=off\" start > /dev/null 2>&1");
    return running_;
  }
  // -m fast: clients are disconnected, the server shuts down cleanly; immediate: like a crash.
  bool Stop(bool immediate = false) {
    if (!running_) return true;
    running_ = !Run(as_user_ + "'" + bin_ + "/pg_ctl' -D '" + dir_ + "/data' -m " +
                    (immediate ? "immediate" : "fast") + " -w stop > /dev/null 2>&1");
    return !running_;
  }

  using Row = std::vector<std::optional<std::string>>;
  // Runs one statement with text parameters; the rows as text (nullopt: NULL). ADD_FAILURE on
  // an error.
  std::vector<Row> Query(const std::string& sql, const std::vector<std::string>& params = {}) {
    std::vector<Row> rows;
    PGconn* c = PQconnectdb(uri().c_str());
    if (PQstatus(c) != CONNECTION_OK) {
      ADD_FAILURE() << "PostgreSQL: " << PQerrorMessage(c);
      PQfinish(c);
      return rows;
    }
    std::vector<const char*> values;
    values.reserve(params.size());
    for (const auto& p : params) values.push_back(p.c_str());
    PGresult* r = PQexecParams(c, sql.c_str(), static_cast<int>(values.size()), nullptr,
                               values.data(), nullptr, nullptr, 0);
    const auto st = PQresultStatus(r);
    if (st != PGRES_TUPLES_OK && st != PGRES_COMMAND_OK) {
      ADD_FAILURE() << sql << ": " << PQresultErrorMessage(r);
    } else {
      for (int i = 0; i < PQntuples(r); ++i) {
        Row row;
        for (int j = 0; j < PQnfields(r); ++j) {
          row.push_back(PQgetisnull(r, i, j) ? std::nullopt
                                             : std::optional<std::string>(PQgetvalue(r, i, j)));
        }
        rows.push_back(std::move(row));
      }
    }
    PQclear(r);
    PQfinish(c);
    return rows;
  }
  // SELECT COUNT(*) ...; -1 when the table is not there (yet) or the server is down.
  int64_t Count(const std::string& table = "conflicts") {
    PGconn* c = PQconnectdb(uri().c_str());
    int64_t n = -1;
    if (PQstatus(c) == CONNECTION_OK) {
      PGresult* r = PQexec(c, ("SELECT COUNT(*) FROM " + table).c_str());
      if (PQresultStatus(r) == PGRES_TUPLES_OK) n = std::atoll(PQgetvalue(r, 0, 0));
      PQclear(r);
    }
    PQfinish(c);
    return n;
  }

 private:
  static bool Run(const std::string& cmd) { return std::system(cmd.c_str()) == 0; }
  std::string bin_, dir_, as_user_;
  int port_ = 0;
  bool initialised_ = false, running_ = false;
};

}  // namespace p2cws::testing

// PostgreSQL server binaries and mosquitto, per the P2CWS_REQUIRE_* policy (test_paths.h).
#define P2CWS_REQUIRE_POSTGRES_SERVER()                                           \
  P2CWS_REQUIRE_OR_SKIP_(p2cws::testing::PgBinDir().empty(),                      \
                         "PostgreSQL server binaries (initdb, pg_ctl) not found", \
                         "apt-get install postgresql (scripts/setup.sh), or set P2CWS_PG_BINDIR")
#define P2CWS_REQUIRE_MOSQUITTO()                                                     \
  P2CWS_REQUIRE_OR_SKIP_(!p2cws::testing::HaveMosquitto(), "mosquitto not installed", \
                         "apt-get install mosquitto (scripts/setup.sh)")
