#include "track/mot_format.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <limits>
#include <set>
#include <sstream>
#include <utility>

#include "core/error.h"

namespace p2cws::track {
namespace {

constexpr int kMinColumns = 6;   // frame, id, left, top, width, height
constexpr int kUsedColumns = 7;  // + conf

// Splits on commas and runs of whitespace; returns false if a field is empty between commas.
bool SplitFields(const std::string& line, std::vector<std::string>* fields) {
  fields->clear();
  std::string cur;
  bool have = false;         // `cur` holds a field in progress
  bool after_comma = false;  // the last separator was a comma (an empty field would follow)
  for (char ch : line) {
    if (ch == ',') {
      if (!have && (after_comma || fields->empty())) return false;
      if (have) fields->push_back(cur);
      cur.clear();
      have = false;
      after_comma = true;
    } else if (ch == ' ' || ch == '\t' || ch == '\r') {
      if (have) {
        fields->push_back(cur);
        cur.clear();
        have = false;
        after_comma = false;
      }
    } else {
      cur.push_back(ch);
      have = true;
    }
  }
  if (have) fields->push_back(cur);  // a trailing comma ("1,2,3,") is tolerated
  return true;
}

bool ParseDouble(const std::string& s, double* out) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || errno == ERANGE) return false;
  *out = v;
  return true;
}

bool IsIntegral(double v) { return std::isfinite(v) && std::floor(v) == v; }

class LineReader {
 public:
  LineReader(const std::string& name, const MotReadOptions& options, MotFile* file)
      : name_(name), options_(options), file_(file) {}

  void Consume(const std::string& raw, int line_no) {
    ++file_->stats.lines;
    const size_t first = raw.find_first_not_of(" \t\r");
    if (first == std::string::npos || raw[first] == '#') return;
    if (!SplitFields(raw, &fields_)) return Skip(line_no, "empty field");
    if (static_cast<int>(fields_.size()) < kMinColumns) return Skip(line_no, "too few columns");
    double v[kUsedColumns] = {0, 0, 0, 0, 0, 0, 1.0};
    const int n = std::min<int>(kUsedColumns, fields_.size());
    for (int k = 0; k < n; ++k) {
      if (!ParseDouble(fields_[k], &v[k])) return Skip(line_no, "not a number");
    }
    for (double x : v) {
      if (!std::isfinite(x)) return Skip(line_no, "non-finite value");
    }
    if (!IsIntegral(v[0]) || v[0] < 0 || v[0] > kMaxMotFrame) return Skip(line_no, "bad frame");
    MotRecord rec;
    rec.frame = static_cast<int64_t>(v[0]);
    if (options_.kind == MotFileKind::kTracks) {
      if (!IsIntegral(v[1]) || std::abs(v[1]) > std::numeric_limits<int>::max()) {
        return Skip(line_no, "bad id");
      }
      rec.id = static_cast<int>(v[1]);
    }
    if (v[4] <= 0 || v[5] <= 0) return Skip(line_no, "non-positive width or height");
    rec.box = {v[2] - 1.0, v[3] - 1.0, v[4], v[5]};
    if (!rec.box.Valid()) return Skip(line_no, "box not finite or not positive");
    rec.score = static_cast<float>(v[6]);
    if (options_.kind == MotFileKind::kTracks && !seen_.insert({rec.frame, rec.id}).second) {
      return Skip(line_no, "duplicate id in frame");
    }
    rec.line = line_no;
    if (!file_->records.empty() && rec.frame < file_->records.back().frame) {
      ++file_->stats.out_of_order;
    }
    file_->records.push_back(rec);
    ++file_->stats.records;
  }

 private:
  void Skip(int line_no, const char* reason) {
    std::ostringstream msg;
    msg << name_ << ":" << line_no << ": " << reason;
    if (options_.strict) throw core::Error(msg.str());
    ++file_->stats.skipped;
    ++file_->stats.skipped_by_reason[reason];
    if (static_cast<int>(file_->stats.messages.size()) < options_.max_messages) {
      file_->stats.messages.push_back(msg.str());
    }
  }

  const std::string& name_;
  const MotReadOptions& options_;
  MotFile* file_;
  std::vector<std::string> fields_;
  std::set<std::pair<int64_t, int>> seen_;
};

}  // namespace

MotFile ParseMot(std::istream& in, const std::string& name, const MotReadOptions& options) {
  MotFile file;
  LineReader reader(name, options, &file);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) reader.Consume(line, ++line_no);
  if (in.bad()) throw core::Error(name + ": read error after line " + std::to_string(line_no));
  std::stable_sort(file.records.begin(), file.records.end(),
                   [](const MotRecord& a, const MotRecord& b) { return a.frame < b.frame; });
  return file;
}

MotFile ReadMotFile(const std::string& path, const MotReadOptions& options) {
  std::ifstream in(path);
  if (!in) throw core::Error(path + ": cannot open MOTChallenge file");
  return ParseMot(in, path, options);
}

namespace {
void WriteLine(std::ostream& out, int64_t frame, int id, const core::BoxTlwhPx& b, float score) {
  out << frame << ',' << id << ',' << b.x + 1.0 << ',' << b.y + 1.0 << ',' << b.w << ',' << b.h
      << ',' << score << ",-1,-1,-1\n";
}

class FixedFormat {  // restores the stream's format on scope exit
 public:
  explicit FixedFormat(std::ostream& out)
      : out_(out), flags_(out.flags()), precision_(out.precision()) {
    out << std::fixed << std::setprecision(3);
  }
  ~FixedFormat() {
    out_.flags(flags_);
    out_.precision(precision_);
  }

 private:
  std::ostream& out_;
  std::ios::fmtflags flags_;
  std::streamsize precision_;
};
}  // namespace

void WriteMotTracks(std::ostream& out, int64_t frame, const std::vector<core::Track>& tracks) {
  FixedFormat fmt(out);
  for (const auto& t : tracks) WriteLine(out, frame, t.id, t.box, t.score);
}

void WriteMotRecords(std::ostream& out, const std::vector<MotRecord>& records) {
  FixedFormat fmt(out);
  for (const auto& r : records) WriteLine(out, r.frame, r.id, r.box, r.score);
}

MotSeqInfo ReadMotSeqInfo(const std::string& det_path, const MotSeqInfo& known) {
  MotSeqInfo info = known;
  const auto slash = det_path.find_last_of('/');
  const std::string det_dir = slash == std::string::npos ? "." : det_path.substr(0, slash);
  info.path = det_dir + "/../seqinfo.ini";
  std::ifstream in(info.path);
  info.found = static_cast<bool>(in);
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq);
    try {
      if (key == "frameRate" && info.frame_rate <= 0)
        info.frame_rate = std::stod(line.substr(eq + 1));
      if (key == "seqLength" && info.length <= 0) info.length = std::stoll(line.substr(eq + 1));
    } catch (const std::exception&) {
      info.warnings.push_back(info.path + ": ignoring unreadable '" + line + "'");
    }
  }
  return info;
}

std::string DescribeReadStats(const MotReadStats& stats) {
  std::ostringstream s;
  s << stats.records << " records";
  if (stats.skipped > 0) {
    s << ", " << stats.skipped << " lines skipped (";
    bool first = true;
    for (const auto& [reason, count] : stats.skipped_by_reason) {
      s << (first ? "" : ", ") << reason << ": " << count;
      first = false;
    }
    s << ")";
  }
  if (stats.out_of_order > 0) s << ", " << stats.out_of_order << " out-of-order lines sorted";
  return s.str();
}

}  // namespace p2cws::track
