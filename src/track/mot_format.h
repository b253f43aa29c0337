// MOTChallenge text files (detections, ground truth, tracker output), read and written, and the
// seqinfo.ini of MOT16+ sequences (ReadMotSeqInfo, below).
//
// Line format (MOT15 and later; commas, or spaces/tabs as py-motmetrics also accepts):
//   frame, id, bb_left, bb_top, bb_width, bb_height, conf[, x, y, z | class, visibility]
// `frame` is 1-based, boxes are 1-based pixels. On reading, boxes are shifted to the project's
// 0-based image pixels (x - 1, y - 1); WriteMotTracks() shifts back. Only the first 7 columns
// are used; a line with 6 columns gets conf = 1.
//
// Bad input never crashes and never silently changes results:
//  * blank lines and lines starting with '#' are ignored;
//  * a line that cannot be used (too few columns, text where a number belongs, a non-integer or
//    out-of-range frame/id, NaN/inf anywhere, width or height <= 0, a second box for the same
//    (frame, id) in an id file) is skipped and counted by reason, and the first few are kept as
//    "file:line: reason" messages; with `strict`, the first one throws core::Error instead;
//  * lines need not be sorted: records are returned sorted by frame (stable, so the file order
//    within a frame is kept) and the out-of-order lines are counted.
// A file that cannot be opened throws core::Error naming it.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include "core/types.h"

namespace p2cws::track {

// What the id column means in the file being read.
enum class MotFileKind {
  kDetections,  // id ignored (MOTChallenge det.txt has -1)
  kTracks,      // ground truth or tracker output: id must be an integer, unique per frame
};

struct MotReadOptions {
  MotFileKind kind = MotFileKind::kTracks;
  bool strict = false;   // throw core::Error on the first unusable line instead of skipping it
  int max_messages = 5;  // how many skipped-line messages to keep
};

struct MotRecord {
  int64_t frame = 0;    // as in the file (1-based by convention)
  int id = -1;          // -1 for detection files
  core::BoxTlwhPx box;  // 0-based image pixels
  float score = 1.f;    // the conf column
  int line = 0;         // 1-based line number in the file, for messages
};

struct MotReadStats {
  int64_t lines = 0;         // lines read, blank and comment lines included
  int64_t records = 0;       // lines that became records
  int64_t skipped = 0;       // unusable lines (sum over `skipped_by_reason`)
  int64_t out_of_order = 0;  // records whose frame is smaller than the previous record's
  std::map<std::string, int64_t> skipped_by_reason;
  std::vector<std::string> messages;  // first `max_messages` skipped lines, "file:line: reason"
};

struct MotFile {
  std::vector<MotRecord> records;  // sorted by frame, file order within a frame
  MotReadStats stats;
};

// Frames above this are rejected as corrupt (about 92 hours at 30 fps).
constexpr int64_t kMaxMotFrame = 10'000'000;

MotFile ReadMotFile(const std::string& path, const MotReadOptions& options);
// `name` is used in messages in place of a path.
MotFile ParseMot(std::istream& in, const std::string& name, const MotReadOptions& options);

// Write one line per track / record: frame, id, box (1-based), score, -1, -1, -1.
void WriteMotTracks(std::ostream& out, int64_t frame, const std::vector<core::Track>& tracks);
void WriteMotRecords(std::ostream& out, const std::vector<MotRecord>& records);

// One-line human summary of `stats` ("321 records, 2 lines skipped (non-finite value: 2)").
std::string DescribeReadStats(const MotReadStats& stats);

// --- seqinfo.ini --------------------------------------------------------------------------------
//
// MOT16 and later sequences describe themselves in <seq>/seqinfo.ini, beside the <seq>/det/
// folder of their detection file (MOT15 has none):
//   [Sequence]
//   frameRate=30
//   seqLength=600
// Only the lines `frameRate=<number>` and `seqLength=<integer>` are read (key spelled exactly,
// no spaces before '='); sections, other keys and lines without '=' are ignored. A value is the
// number at its start (std::stod / std::stoll); one that does not start with a number (or is out
// of range) is skipped with a warning, and its field stays unknown (docs/TRACKING.md, "Bad
// input").
struct MotSeqInfo {
  double frame_rate = 0;              // frameRate, frames per second; <= 0: unknown
  int64_t length = 0;                 // seqLength, frames; <= 0: unknown
  std::string path;                   // the file consulted: <dir of det_path>/../seqinfo.ini
  bool found = false;                 // it could be opened
  std::vector<std::string> warnings;  // "<path>: ignoring unreadable '<line>'", for the log
};

// The seqinfo.ini of the sequence whose detection file is `det_path` (<seq>/det/det.txt ->
// <seq>/det/../seqinfo.ini). Fields of `known` that are already known (> 0, e.g. given on the
// command line) are kept and their key is not read; likewise the first value > 0 read for a key
// is kept over later lines. A missing file is not an error: the result is `known` with
// found = false, and the caller falls back (`p2cws track`: 30 fps, the last frame of the
// detections). Never throws.
MotSeqInfo ReadMotSeqInfo(const std::string& det_path, const MotSeqInfo& known = {});

}  // namespace p2cws::track
