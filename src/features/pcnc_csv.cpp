#include "features/pcnc_csv.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/error.h"

namespace p2cws::features {
namespace {

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  while (true) {
    size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      out.push_back(line.substr(start));
      return out;
    }
    out.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

bool IsMissing(std::string_view s) { return s.empty() || s == "nan" || s == "NaN" || s == "NAN"; }

[[noreturn]] void Fail(const std::string& path, int line, const std::string& column,
                       const std::string& what) {
  throw core::Error(path + ": line " + std::to_string(line) + ", column '" + column + "': " + what);
}

float ParseFloat(std::string_view s, const std::string& path, int line, const std::string& col) {
  if (IsMissing(s)) return std::numeric_limits<float>::quiet_NaN();
  float v = 0;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec == std::errc::result_out_of_range)
    Fail(path, line, col, "'" + std::string(s) + "' out of range");
  if (ec != std::errc() || ptr != s.data() + s.size())
    Fail(path, line, col, "'" + std::string(s) + "' is not a number");
  if (!std::isfinite(v)) Fail(path, line, col, "'" + std::string(s) + "' is not finite");
  return v;
}

int64_t ParseInteger(std::string_view s, const std::string& path, int line,
                     const std::string& col) {
  if (IsMissing(s)) Fail(path, line, col, "empty, but this column may not be missing");
  int64_t v = 0;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec == std::errc() && ptr == s.data() + s.size()) return v;
  // pandas may write integral columns as floats ("12.0").
  double d = 0;
  auto [ptr2, ec2] = std::from_chars(s.data(), s.data() + s.size(), d);
  if (ec2 == std::errc() && ptr2 == s.data() + s.size() && std::isfinite(d) && d == std::floor(d) &&
      std::fabs(d) < 9e15)
    return static_cast<int64_t>(d);
  Fail(path, line, col, "'" + std::string(s) + "' is not an integer");
}

}  // namespace

const std::string& FeatureColumnName(int i) { return features::FeatureValueName(i); }

std::vector<PcncTrack> ReadPcncCsv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::Error(path + ": cannot open for reading");
  std::string line;
  if (!std::getline(in, line)) throw core::Error(path + ": empty file, expected a header line");

  // Header: map every required column to its field index.
  std::vector<std::string_view> header = SplitFields(line);
  std::vector<std::string> header_names;
  header_names.reserve(header.size());
  for (auto h : header) header_names.emplace_back(Trim(h));
  auto find_col = [&](const std::string& name) {
    auto it = std::find(header_names.begin(), header_names.end(), name);
    return it == header_names.end() ? -1 : static_cast<int>(it - header_names.begin());
  };
  std::vector<std::string> missing;
  const int c_video = find_col("video"), c_ped = find_col("ped_id"), c_frame = find_col("frame");
  const int c_cross = find_col("crossing");
  for (auto [c, name] :
       {std::pair{c_video, "video"}, {c_ped, "ped_id"}, {c_frame, "frame"}, {c_cross, "crossing"}})
    if (c < 0) missing.emplace_back(name);
  std::array<int, kNumFeatureColumns> c_feat{};
  for (int i = 0; i < kNumFeatureColumns; ++i) {
    c_feat[i] = find_col(FeatureColumnName(i));
    if (c_feat[i] < 0) missing.push_back(FeatureColumnName(i));
  }
  if (!missing.empty()) {
    std::string list;
    for (size_t i = 0; i < missing.size() && i < 8; ++i) list += (i ? ", " : "") + missing[i];
    if (missing.size() > 8) list += ", ... (" + std::to_string(missing.size()) + " in all)";
    throw core::Error(path + ": line 1 (header): missing column(s) " + list);
  }

  std::vector<PcncTrack> tracks;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    std::string_view lv = Trim(line);
    if (lv.empty()) continue;  // tolerate blank lines (e.g. a trailing one)
    std::vector<std::string_view> f = SplitFields(lv);
    if (f.size() != header.size())
      throw core::Error(path + ": line " + std::to_string(line_no) + ": " +
                        std::to_string(f.size()) + " fields, header has " +
                        std::to_string(header.size()));
    for (auto& s : f) s = Trim(s);
    const std::string video(f[c_video]), ped(f[c_ped]);
    if (video.empty()) Fail(path, line_no, "video", "empty, but this column may not be missing");
    if (ped.empty()) Fail(path, line_no, "ped_id", "empty, but this column may not be missing");
    if (tracks.empty() || tracks.back().video != video || tracks.back().ped_id != ped) {
      for (const auto& t : tracks)
        if (t.video == video && t.ped_id == ped)
          Fail(path, line_no, "ped_id",
               "track (video " + video + ", ped_id " + ped +
                   ") resumes after other rows; rows of a track must be "
                   "contiguous");
      tracks.push_back(PcncTrack{path, video, ped, {}});
    }
    PcncRow row;
    row.frame = ParseInteger(f[c_frame], path, line_no, "frame");
    if (!tracks.back().rows.empty() && row.frame <= tracks.back().rows.back().frame)
      Fail(path, line_no, "frame",
           "frame " + std::to_string(row.frame) + " does not come after the previous row's " +
               std::to_string(tracks.back().rows.back().frame));
    for (int i = 0; i < kNumFeatureColumns; ++i)
      row.values[i] = ParseFloat(f[c_feat[i]], path, line_no, FeatureColumnName(i));
    const int64_t cross = ParseInteger(f[c_cross], path, line_no, "crossing");
    if (cross != 0 && cross != 1)
      Fail(path, line_no, "crossing", "must be 0 or 1, got " + std::to_string(cross));
    row.crossing = static_cast<int>(cross);
    tracks.back().rows.push_back(row);
  }
  if (tracks.empty()) throw core::Error(path + ": no data rows after the header");
  return tracks;
}

std::vector<PcncTrack> ReadPcncDir(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw core::Error(dir + ": not a folder");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() == ".csv") files.push_back(e.path().string());
  if (ec) throw core::Error(dir + ": cannot list: " + ec.message());
  if (files.empty()) throw core::Error(dir + ": no *.csv file in this folder");
  std::sort(files.begin(), files.end());
  std::vector<PcncTrack> all;
  for (const auto& f : files)
    for (auto& t : ReadPcncCsv(f)) all.push_back(std::move(t));
  return all;
}

void WritePcncCsv(const std::string& path, const std::vector<PcncTrack>& tracks) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw core::Error(path + ": cannot open for writing");
  out << ",video,ped_id,frame";
  for (int i = 0; i < kNumFeatureColumns; ++i) out << ',' << FeatureColumnName(i);
  out << ",crossing\n";
  int64_t index = 0;
  char buf[64];
  for (const auto& t : tracks) {
    if (t.video.empty() || t.ped_id.empty() || t.video.find(',') != std::string::npos ||
        t.ped_id.find(',') != std::string::npos)
      throw core::Error(path + ": track video '" + t.video + "' / ped_id '" + t.ped_id +
                        "' must be non-empty and free of commas");
    for (const auto& r : t.rows) {
      out << index++ << ',' << t.video << ',' << t.ped_id << ',' << r.frame;
      for (float v : r.values) {
        out << ',';
        if (std::isnan(v)) continue;
        std::snprintf(buf, sizeof(buf), "%.9g", static_cast<double>(v));
        out << buf;
      }
      out << ',' << r.crossing << '\n';
    }
  }
  if (!out) throw core::Error(path + ": write failed");
}

}  // namespace p2cws::features
