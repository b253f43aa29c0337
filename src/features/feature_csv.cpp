#include "features/feature_csv.h"

#include <charconv>
#include <cmath>

#include "core/error.h"
#include "features/pcnc_csv.h"

namespace p2cws::features {

std::string ShortestDouble(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

FeatureCsvWriter::FeatureCsvWriter(const std::string& path, FeatureCsvOptions options)
    : path_(path), options_(options), out_(path, std::ios::binary | std::ios::trunc) {
  if (!out_) throw core::Error(path + ": cannot open for writing");
  out_ << ",video,ped_id,frame";
  for (int i = 0; i < kNumFeatureColumns; ++i) out_ << ',' << FeatureColumnName(i);
  if (options_.crossing != FeatureCsvOptions::Crossing::kNone) out_ << ",crossing";
  if (options_.t_us) out_ << ",t_us";
  out_ << '\n';
}

void FeatureCsvWriter::Write(const std::string& video, const std::string& ped_id, int64_t frame,
                             const features::FeatureValues& v, bool pose_present, int crossing,
                             int64_t t_us) {
  out_ << index_++ << ',' << video << ',' << ped_id << ',' << frame;
  for (int i = 0; i < kNumFeatureColumns; ++i) {
    out_ << ',';
    if (i < kNumPoseValues && !pose_present) continue;
    if (std::isnan(v[i])) continue;
    if (i == kColNGroup || i == kColELoc)
      out_ << static_cast<int64_t>(v[i]);
    else
      out_ << ShortestDouble(v[i]);
  }
  if (options_.crossing == FeatureCsvOptions::Crossing::kEmpty) out_ << ',';
  if (options_.crossing == FeatureCsvOptions::Crossing::kValues) out_ << ',' << (crossing ? 1 : 0);
  if (options_.t_us) out_ << ',' << t_us;
  out_ << '\n';
}

void FeatureCsvWriter::Close() {
  out_.flush();
  if (!out_) throw core::Error(path_ + ": write failed");
  out_.close();
}

}  // namespace p2cws::features
