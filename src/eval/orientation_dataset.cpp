#include "eval/orientation_dataset.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "core/error.h"
#include "core/paths.h"
#include "eval/orientation_eval.h"
#include "orientation/orientation.h"

namespace p2cws::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(Trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(Trim(cur));
  return out;
}

std::optional<double> ParseDouble(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::string DirName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash);
}

std::string BaseName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string JoinPath(const std::string& dir, const std::string& rel) {
  if (rel.empty() || rel[0] == '/' || dir.empty()) return rel;
  return dir + "/" + rel;
}

std::string StripExtension(const std::string& name) {
  const size_t dot = name.find_last_of('.');
  const size_t slash = name.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return name;
  return name.substr(0, dot);
}

// --- A minimal XML reader: elements, text and entities; attributes, comments, processing
// instructions and DOCTYPE are skipped. Enough for the .al annotation lists. ------------------

struct XmlNode {
  std::string name, text;
  int line = 0;
  std::vector<std::unique_ptr<XmlNode>> children;

  const XmlNode* Child(const std::string& n) const {
    for (const auto& c : children) {
      if (c->name == n) return c.get();
    }
    return nullptr;
  }
};

class XmlReader {
 public:
  XmlReader(std::string text, std::string file) : s_(std::move(text)), file_(std::move(file)) {}

  std::unique_ptr<XmlNode> ParseDocument() {
    SkipMisc();
    if (pos_ >= s_.size() || s_[pos_] != '<') Fail("no root element");
    auto root = ParseElement();
    SkipMisc();
    if (pos_ < s_.size()) Fail("content after the root element");
    return root;
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw core::Error(file_ + ":" + std::to_string(line_) + ": malformed XML: " + what);
  }
  void Advance(size_t n) {
    for (size_t i = 0; i < n && pos_ < s_.size(); ++i, ++pos_) {
      if (s_[pos_] == '\n') ++line_;
    }
  }
  bool StartsWith(const char* p) const { return s_.compare(pos_, std::strlen(p), p) == 0; }
  void SkipUntil(const char* end) {
    const size_t at = s_.find(end, pos_);
    if (at == std::string::npos)
      Fail(std::string("unterminated construct, expected '") + end + "'");
    Advance(at + std::strlen(end) - pos_);
  }
  void SkipSpace() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) Advance(1);
  }
  // Whitespace, comments, <?...?> and <!DOCTYPE ...> between elements.
  void SkipMisc() {
    for (;;) {
      SkipSpace();
      if (StartsWith("<?"))
        SkipUntil("?>");
      else if (StartsWith("<!--"))
        SkipUntil("-->");
      else if (StartsWith("<!"))
        SkipUntil(">");
      else
        return;
    }
  }
  std::string ParseName() {
    const size_t b = pos_;
    while (pos_ < s_.size()) {
      const char c = s_[pos_];
      if (std::isspace(static_cast<unsigned char>(c)) || c == '>' || c == '/' || c == '<') break;
      Advance(1);
    }
    if (pos_ == b) Fail("element without a name");
    return s_.substr(b, pos_ - b);
  }
  void AppendText(std::string* out, size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) {
      if (s_[i] != '&') {
        *out += s_[i];
        continue;
      }
      const size_t semi = s_.find(';', i);
      if (semi == std::string::npos || semi > e) Fail("bad entity");
      const std::string ent = s_.substr(i + 1, semi - i - 1);
      if (ent == "lt")
        *out += '<';
      else if (ent == "gt")
        *out += '>';
      else if (ent == "amp")
        *out += '&';
      else if (ent == "quot")
        *out += '"';
      else if (ent == "apos")
        *out += '\'';
      else if (!ent.empty() && ent[0] == '#')
        *out += '?';  // numeric refs: not needed here
      else
        Fail("unknown entity &" + ent + ";");
      i = semi;
    }
  }
  std::unique_ptr<XmlNode> ParseElement() {
    auto node = std::make_unique<XmlNode>();
    node->line = line_;
    Advance(1);  // '<'
    node->name = ParseName();
    // Attributes are skipped (respecting quotes).
    while (pos_ < s_.size() && s_[pos_] != '>' && !StartsWith("/>")) {
      if (s_[pos_] == '"' || s_[pos_] == '\'') {
        const char q = s_[pos_];
        Advance(1);
        while (pos_ < s_.size() && s_[pos_] != q) Advance(1);
        if (pos_ >= s_.size()) Fail("unterminated attribute of <" + node->name + ">");
      }
      Advance(1);
    }
    if (pos_ >= s_.size()) Fail("unterminated tag <" + node->name + ">");
    if (StartsWith("/>")) {
      Advance(2);
      return node;
    }
    Advance(1);  // '>'
    for (;;) {
      const size_t b = pos_;
      while (pos_ < s_.size() && s_[pos_] != '<') Advance(1);
      AppendText(&node->text, b, pos_);
      if (pos_ >= s_.size()) Fail("element <" + node->name + "> is not closed");
      if (StartsWith("<!--")) {
        SkipUntil("-->");
      } else if (StartsWith("<![CDATA[")) {
        const size_t e = s_.find("]]>", pos_);
        if (e == std::string::npos) Fail("unterminated CDATA");
        node->text += s_.substr(pos_ + 9, e - pos_ - 9);
        Advance(e + 3 - pos_);
      } else if (StartsWith("</")) {
        Advance(2);
        const std::string closing = ParseName();
        SkipSpace();
        if (pos_ >= s_.size() || s_[pos_] != '>') Fail("bad closing tag </" + closing);
        Advance(1);
        if (closing != node->name) {
          Fail("</" + closing + "> closes <" + node->name + "> opened on line " +
               std::to_string(node->line));
        }
        return node;
      } else if (StartsWith("<?")) {
        SkipUntil("?>");
      } else {
        node->children.push_back(ParseElement());
      }
    }
  }

  std::string s_, file_;
  size_t pos_ = 0;
  int line_ = 1;
};

std::string ReadWholeFile(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::Error(std::string(what) + " '" + path + "' not found or unreadable");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::optional<double> ChildNumber(const XmlNode& n, const char* name) {
  const XmlNode* c = n.Child(name);
  if (!c) return std::nullopt;
  return ParseDouble(Trim(c->text));
}

// "test/00012.png", "./test/00012.png" -> "test/00012"
std::string TudImageKey(std::string name) {
  name = Trim(name);
  while (name.rfind("./", 0) == 0) name = name.substr(2);
  return StripExtension(name);
}

// Hara's "<folder>_<stem>[.png]" -> "<folder>/<stem>", with "val" meaning "validate".
std::optional<std::string> HaraKey(const std::string& id) {
  const size_t us = id.find('_');
  if (us == std::string::npos || us == 0 || us + 1 >= id.size()) return std::nullopt;
  std::string folder = id.substr(0, us);
  if (folder == "val") folder = "validate";
  return folder + "/" + StripExtension(id.substr(us + 1));
}

}  // namespace

ImageRef ParseImageRef(const std::string& text, const std::string& base_dir) {
  ImageRef ref;
  const size_t hash = text.find_last_of('#');
  std::string path = text;
  if (hash != std::string::npos) {
    const std::string frame = text.substr(hash + 1);
    const bool digits = !frame.empty() && std::all_of(frame.begin(), frame.end(), [](char c) {
      return std::isdigit(static_cast<unsigned char>(c));
    });
    if (!digits || frame.size() > 9) {
      throw core::Error("image reference '" + text + "': the part after '#' must be a frame " +
                        "number (0-based)");
    }
    ref.frame = std::atoi(frame.c_str());
    path = text.substr(0, hash);
  }
  if (path.empty()) throw core::Error("image reference '" + text + "': empty path");
  ref.path = JoinPath(base_dir, path);
  // The bundled demo video by name (e.g. "vtest.avi#120") when it is not beside the list.
  const std::string demo = core::DemoVideo();
  if (ref.frame >= 0 && !core::FileExists(ref.path) && path.find('/') == std::string::npos &&
      path == BaseName(demo)) {
    ref.path = demo;
  }
  return ref;
}

cv::Mat LoadImageRef(const ImageRef& ref) {
  if (!core::FileExists(ref.path)) throw core::Error("image '" + ref.path + "' not found");
  if (ref.frame < 0) {
    cv::Mat img = cv::imread(ref.path, cv::IMREAD_COLOR);
    if (img.empty()) throw core::Error("'" + ref.path + "' is not an image OpenCV can decode");
    return img;
  }
  cv::VideoCapture cap(ref.path);
  if (!cap.isOpened()) throw core::Error("cannot open video '" + ref.path + "'");
  // Sequential decoding: seeking is not frame-exact for every codec.
  cv::Mat frame;
  for (int i = 0; i <= ref.frame; ++i) {
    if (!cap.read(frame) || frame.empty()) {
      throw core::Error("video '" + ref.path + "' has only " + std::to_string(i) +
                        " frames; frame " + std::to_string(ref.frame) + " requested");
    }
  }
  return frame;
}

SampleImages::SampleImages(const std::vector<OrientationSample>& samples) {
  for (const auto& s : samples) {
    if (s.frame >= 0 && s.problem.empty()) wanted_[s.image_path].push_back(s.frame);
  }
}

cv::Mat SampleImages::Get(const OrientationSample& s, std::string* error) {
  error->clear();
  if (s.frame < 0) {
    if (s.image_path != last_path_) {
      last_path_ = s.image_path;
      last_error_.clear();
      last_image_.release();
      try {
        last_image_ = LoadImageRef({s.image_path, -1});
      } catch (const core::Error& e) {
        last_error_ = e.what();
      }
    }
    *error = last_error_;
    return last_image_;
  }
  VideoFrames& v = videos_[s.image_path];
  if (!v.loaded) {
    v.loaded = true;
    std::vector<int> want = wanted_[s.image_path];
    if (want.empty()) want.push_back(s.frame);
    std::sort(want.begin(), want.end());
    cv::VideoCapture cap;
    if (!core::FileExists(s.image_path)) {
      v.error = "video '" + s.image_path + "' not found";
    } else if (!cap.open(s.image_path)) {
      v.error = "cannot open video '" + s.image_path + "'";
    } else {
      cv::Mat frame;
      size_t k = 0;
      for (int i = 0; k < want.size() && cap.read(frame) && !frame.empty(); ++i) {
        while (k < want.size() && want[k] == i) {
          v.frames[i] = frame.clone();
          ++k;
        }
      }
    }
  }
  if (!v.error.empty()) {
    *error = v.error;
    return {};
  }
  const auto it = v.frames.find(s.frame);
  if (it == v.frames.end()) {
    *error = "frame " + std::to_string(s.frame) + " is past the end of '" + s.image_path + "'";
    return {};
  }
  return it->second;
}

std::vector<OrientationSample> LoadOrientationList(const std::string& csv_path) {
  std::ifstream in(csv_path);
  if (!in) throw core::Error("orientation list '" + csv_path + "' not found or unreadable");
  const std::string base = DirName(csv_path);
  std::vector<OrientationSample> out;
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto f = SplitCsv(t);
    const std::string where = csv_path + ":" + std::to_string(line_no);
    if (!header_seen) {
      const std::vector<std::string> want = {"image", "x", "y", "w", "h", "orientation_deg"};
      if (f.size() < want.size() || !std::equal(want.begin(), want.end(), f.begin()) ||
          (f.size() == 7 && f[6] != "camera") || f.size() > 7) {
        throw core::Error(where + ": header must be 'image,x,y,w,h,orientation_deg[,camera]'");
      }
      header_seen = true;
      continue;
    }
    OrientationSample s;
    s.where = where;
    s.truth_deg = kNaN;
    s.image = f.empty() ? std::string() : f[0];
    if (f.size() != 6 && f.size() != 7) {
      s.problem = where + ": expected 6 or 7 columns, got " + std::to_string(f.size());
      out.push_back(s);
      continue;
    }
    try {
      const ImageRef ref = ParseImageRef(f[0], base);
      s.image_path = ref.path;
      s.frame = ref.frame;
      s.camera = ref.frame >= 0 ? BaseName(ref.path) : "default";
    } catch (const core::Error& e) {
      s.problem = where + ": " + e.what();
    }
    std::optional<double> v[5];
    const char* names[5] = {"x", "y", "w", "h", "orientation_deg"};
    for (int k = 0; k < 5; ++k) {
      v[k] = ParseDouble(f[k + 1]);
      if (!v[k] && s.problem.empty()) {
        s.problem = where + ": " + names[k] + " '" + f[k + 1] + "' is not a number";
      }
    }
    if (v[0] && v[1] && v[2] && v[3]) {
      s.box = {static_cast<float>(*v[0]), static_cast<float>(*v[1]), static_cast<float>(*v[2]),
               static_cast<float>(*v[3])};
      if (!s.box.Valid() && s.problem.empty()) {
        s.problem = where + ": box w and h must be positive";
      }
    }
    if (v[4]) s.truth_deg = orientation::WrapDeg(*v[4]);
    if (f.size() == 7 && !f[6].empty()) s.camera = f[6];
    out.push_back(s);
  }
  if (!header_seen) throw core::Error(csv_path + ": empty list (no header)");
  return out;
}

double TudBinCentreHaraDeg(int id) { return id >= 1 && id <= 8 ? (id - 1) * 45.0 : kNaN; }

std::vector<OrientationSample> LoadTud(const std::string& al_path, const std::string& hara_csv,
                                       const TudConvention& conv, TudLoadReport* report) {
  TudLoadReport local;
  TudLoadReport& rep = report ? *report : local;
  rep = {};
  if (conv.sign != 1 && conv.sign != -1) throw core::Error("TUD convention: sign must be 1 or -1");

  // Hara's angles per image, in file order.
  std::map<std::string, std::vector<double>> hara;
  if (!conv.bins_only) {
    std::ifstream in(hara_csv);
    if (!in) {
      throw core::Error("Hara annotation '" + hara_csv +
                        "' not found (or use the 8-bin ids only: --tud-bins-only)");
    }
    std::string line;
    int line_no = 0;
    while (std::getline(in, line)) {
      ++line_no;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line_no == 1 || Trim(line).empty()) continue;  // header row
      const auto f = SplitCsv(line);
      const auto key = f.empty() ? std::nullopt : HaraKey(f[0]);
      const auto deg = f.size() >= 2 ? ParseDouble(f[1]) : std::nullopt;
      if (!key || !deg) {
        throw core::Error(hara_csv + ":" + std::to_string(line_no) +
                          ": expected '<folder>_<stem>,<degrees>'");
      }
      hara[*key].push_back(*deg);
    }
  }

  const std::string xml = ReadWholeFile(al_path, "TUD annotation list");
  const auto root = XmlReader(xml, al_path).ParseDocument();
  if (root->name != "annotationlist") {
    throw core::Error(al_path + ":" + std::to_string(root->line) + ": root element is <" +
                      root->name + ">, expected <annotationlist>");
  }
  const std::string base = DirName(al_path);
  std::map<std::string, size_t> used;  // image key -> Hara angles consumed
  std::vector<OrientationSample> out;
  for (const auto& ann : root->children) {
    if (ann->name != "annotation") continue;
    const std::string where_ann = al_path + ":" + std::to_string(ann->line);
    const XmlNode* image = ann->Child("image");
    const XmlNode* name = image ? image->Child("name") : nullptr;
    const std::string image_name = name ? Trim(name->text) : std::string();
    ++rep.images;
    const std::string key = TudImageKey(image_name);
    for (const auto& r : ann->children) {
      if (r->name != "annorect") continue;
      ++rep.people;
      OrientationSample s;
      s.where = al_path + ":" + std::to_string(r->line);
      s.image = image_name;
      s.image_path = JoinPath(base, image_name);
      s.truth_deg = kNaN;
      if (image_name.empty()) s.problem = where_ann + ": <annotation> without <image><name>";
      const auto x1 = ChildNumber(*r, "x1"), y1 = ChildNumber(*r, "y1");
      const auto x2 = ChildNumber(*r, "x2"), y2 = ChildNumber(*r, "y2");
      if (x1 && y1 && x2 && y2) {
        s.box = {static_cast<float>(std::min(*x1, *x2)), static_cast<float>(std::min(*y1, *y2)),
                 static_cast<float>(std::fabs(*x2 - *x1)),
                 static_cast<float>(std::fabs(*y2 - *y1))};
        if (!s.box.Valid() && s.problem.empty()) s.problem = s.where + ": empty box";
      } else if (s.problem.empty()) {
        s.problem = s.where + ": <annorect> lacks a numeric x1, y1, x2 or y2";
      }
      if (const XmlNode* sil = r->Child("silhouette")) {
        if (const auto id = ChildNumber(*sil, "id")) s.tud_viewpoint = static_cast<int>(*id);
      }
      double hara_deg = kNaN;
      if (conv.bins_only) {
        hara_deg = TudBinCentreHaraDeg(s.tud_viewpoint);
        if (std::isnan(hara_deg) && s.problem.empty()) {
          s.problem = s.where + ": no silhouette id 1..8 (needed with bins only)";
        }
      } else {
        // Every annorect takes the next Hara angle of its image (the CSV keeps their order).
        const auto it = hara.find(key);
        size_t& k = used[key];
        if (it != hara.end() && k < it->second.size()) {
          hara_deg = it->second[k];
        } else {
          ++rep.without_hara;
          if (s.problem.empty()) {
            s.problem = s.where + ": no Hara angle for person " + std::to_string(k + 1) + " of '" +
                        image_name + "' in " + hara_csv;
          }
        }
        ++k;
        if (!std::isnan(hara_deg) && s.tud_viewpoint >= 1 && s.tud_viewpoint <= 8) {
          ++rep.bin_checked;
          if (CircularErrorDeg(hara_deg, TudBinCentreHaraDeg(s.tud_viewpoint)) <= 22.5) {
            ++rep.bin_agree;
          }
        }
      }
      if (!std::isnan(hara_deg))
        s.truth_deg = orientation::WrapDeg(conv.sign * hara_deg + conv.offset_deg);
      out.push_back(s);
    }
  }
  if (!conv.bins_only) {
    for (const auto& [key, n] : used) {
      const auto it = hara.find(key);
      if (it != hara.end() && it->second.size() > n) {
        rep.unused_hara += static_cast<int>(it->second.size() - n);
        rep.warnings.push_back(key + ": " + std::to_string(it->second.size()) +
                               " Hara angles but " + std::to_string(n) + " annorects");
      }
    }
  }
  if (rep.people == 0) rep.warnings.push_back(al_path + ": no <annorect> found");
  return out;
}

std::string SampleKey(const OrientationSample& s) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "|%d,%d,%d,%d", static_cast<int>(std::lround(s.box.x)),
                static_cast<int>(std::lround(s.box.y)), static_cast<int>(std::lround(s.box.w)),
                static_cast<int>(std::lround(s.box.h)));
  // A video frame is named by the video's file name (lists in different folders may reach the
  // same video by different paths); an image file by its name as annotated.
  if (s.frame >= 0) return BaseName(s.image_path) + "#" + std::to_string(s.frame) + buf;
  std::string name = s.image;
  while (name.rfind("./", 0) == 0) name = name.substr(2);
  return name + buf;
}

}  // namespace p2cws::eval
