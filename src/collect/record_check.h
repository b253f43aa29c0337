// The boundary of the city collector: one MQTT payload of `<prefix>/conflicts`
// (docs/schemas/conflict.schema.json) checked and turned into a conflict row, or rejected with a
// reason.
//
//   Input:  the payload bytes, a RecordCheckConfig (size limit).
//   Output: CheckedRecord: the row (analytics::ConflictRecord, the store's value type) or the
//           reason (`too_large`, `not_json`, `not_object`, `missing_key`, `wrong_type`,
//           `bad_value`) and a detail naming the key.
//
// Every key of the schema is required (null where the schema allows it); types, enums, the
// camera pattern and the numeric domains are checked; text must not hold NUL (PostgreSQL TEXT
// cannot) and integers must fit a BIGINT. Unknown keys are tolerated and flagged (a newer RSU
// must not lose its records in an older city database; the stored columns are the known ones).
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "analytics/conflict_record.h"

namespace p2cws::collect {

struct RecordCheckConfig {
  size_t max_payload_bytes = 64 * 1024;  // a record is ~700 bytes; 64 KiB leaves room for text
  size_t max_text_bytes = 4096;          // one text column (the RSU cuts at 256)
};

struct CheckedRecord {
  std::optional<analytics::ConflictRecord> record;  // set: valid
  std::string reason;                               // set: rejected (one of the reasons above)
  std::string detail;                               // e.g. "key \"max_level\": not an enum value"
  bool unknown_keys = false;                        // valid, but with keys the schema lacks
};

CheckedRecord CheckConflictRecord(const std::string& payload, const RecordCheckConfig& config = {});

}  // namespace p2cws::collect
