// `p2cws collect`: the city's conflict collector (docs/ANALYTICS.md, "City database"). Subscribes
// to the RSUs' conflict records on the city broker (MQTT 5, QoS 1, persistent session) and stores
// each in PostgreSQL once per (rsu_id, conflict_id).
//
//   Input:  CollectOptions (broker, topic filter, PostgreSQL URI, client id, limits).
//   Output: rows in the city database's `conflicts` (pg_store.h); CollectSummary at the end.
//   Errors: core::Error when the first PostgreSQL connection fails or the database holds an
//           unknown schema (a configuration error). Afterwards nothing stops it but `stop`, a
//           signal (SIGTERM / SIGINT) or run_for_s: bad messages are counted and skipped, a
//           broker or database outage is retried with backoff.
//
// Threads: the MQTT thread (libmosquitto, a fresh client per connection, our own loop) checks
// each message (record_check.h) and appends it to an in-memory queue; the writer thread stores
// the queue's head in batches (one transaction each) and removes records only once their
// transaction committed. libmosquitto acknowledges a QoS 1 message (PUBACK) before handing it
// over, so the broker cannot hold what the database has not taken; instead, while the database
// is down or the queue is above `queue_high_water`, the MQTT thread disconnects (normally, the
// session kept for session_expiry_s) and the broker queues the records for the session, handing
// them over after the reconnect, which waits until the database is back and the queue is below
// `queue_resume`. What a crash of this process loses: the queue's records (acknowledged, not yet
// committed; one batch in steady state).
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "collect/record_check.h"

namespace p2cws::collect {

struct CollectOptions {
  std::string mqtt_host = "127.0.0.1";
  int mqtt_port = 1883;
  std::string topic = "city/rsu/+/conflicts";
  std::string postgres_uri;
  std::string client_id = "p2cws-collect";  // fixed: the broker's session is keyed by it
  double run_for_s = 0;                     // 0: until stopped
  int keepalive_s = 30;
  uint32_t session_expiry_s = 7 * 24 * 3600;  // how long the broker keeps our queue offline
  size_t queue_high_water = 10000;            // records waiting: disconnect MQTT above this
  size_t queue_resume = 2000;  // ... and reconnect below this (the database being up)
  size_t batch_max = 500;      // records per transaction
  double retry_min_s = 0.5;    // reconnect backoff (MQTT and PostgreSQL), doubling
  double retry_max_s = 30;
  double drain_at_exit_s = 10;  // at stop, how long to try to store what is queued
  RecordCheckConfig check;
};

struct CollectSummary {
  int64_t received = 0;    // messages handed over by the broker
  int64_t stored = 0;      // new rows
  int64_t duplicates = 0;  // records whose (rsu_id, conflict_id) was already stored
  std::map<std::string, int64_t> rejected;  // by reason (record_check.h; `db_refused`)
  int64_t with_unknown_keys = 0;            // stored, but with keys the schema lacks
  int64_t mqtt_connects = 0;
  int64_t mqtt_pauses = 0;  // disconnects of ours (database down, queue full)
  int64_t db_connects = 0;
  int64_t db_failures = 0;       // batches that met a connection loss (and were retried)
  int64_t unstored_at_exit = 0;  // queued records that could not be stored before the exit
  size_t queue_peak = 0;
  double elapsed_s = 0;
  std::string stop_reason;  // "signal", "run_for", "stop"
};

nlohmann::json ToJson(const CollectSummary& s);

// Runs until `stop` (if given) becomes true, SIGTERM / SIGINT, or run_for_s.
CollectSummary RunCollector(const CollectOptions& options, std::atomic<bool>* stop = nullptr);

}  // namespace p2cws::collect
