// The scenario file loader: every key checked, every problem named with file, key and line.
#include "warn/scenario.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.h"
#include "warn/engine.h"

namespace p2cws::warn {
namespace {

std::string LineOf(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? " (line " + std::to_string(m.line + 1) + ")" : "";
}

// A YAML map with its key path, for reading keys with checked types and rejecting unknown ones.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string file, std::string path,
            const std::vector<std::string>& allowed)
      : node_(node), file_(std::move(file)), path_(std::move(path)) {
    if (!node_.IsMap()) Fail(node_, path_, "expected a map");
    for (const auto& kv : node_) {
      const std::string key = kv.first.Scalar();
      bool known = false;
      for (const auto& a : allowed) known = known || a == key;
      if (!known) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        Fail(kv.first, Key(key), "unknown key (allowed: " + list + ")");
      }
    }
  }

  [[noreturn]] void Fail(const YAML::Node& at, const std::string& key_path,
                         const std::string& what) const {
    throw core::Error(file_ + ": " + key_path + LineOf(at) + ": " + what);
  }
  std::string Key(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  bool Has(const std::string& key) const { return static_cast<bool>(node_[key]); }
  YAML::Node Get(const std::string& key) const {
    const YAML::Node n = node_[key];
    if (!n) Fail(node_, path_.empty() ? "(top level)" : path_, "missing key '" + key + "'");
    return n;
  }
  const std::string& file() const { return file_; }
  const YAML::Node& node() const { return node_; }

  std::string String(const std::string& key) const {
    const YAML::Node n = Get(key);
    if (!n.IsScalar()) Fail(n, Key(key), "expected text");
    return n.Scalar();
  }
  double Number(const std::string& key) const { return ScalarNumber(Get(key), Key(key)); }
  bool Bool(const std::string& key) const {
    const YAML::Node n = Get(key);
    try {
      if (n.IsScalar()) return n.as<bool>();
    } catch (const YAML::Exception&) {
    }
    Fail(n, Key(key), "expected true or false, got '" + (n.IsScalar() ? n.Scalar() : "?") + "'");
  }
  int64_t Integer(const std::string& key) const {
    const YAML::Node n = Get(key);
    try {
      if (n.IsScalar()) return n.as<int64_t>();
    } catch (const YAML::Exception&) {
    }
    Fail(n, Key(key), "expected an integer, got '" + (n.IsScalar() ? n.Scalar() : "?") + "'");
  }

  double ScalarNumber(const YAML::Node& n, const std::string& key_path) const {
    double v = 0;
    bool ok = n.IsScalar();
    if (ok) {
      try {
        v = n.as<double>();
      } catch (const YAML::Exception&) {
        ok = false;
      }
    }
    if (!ok) {
      Fail(n, key_path, "expected a number, got '" + (n.IsScalar() ? n.Scalar() : "?") + "'");
    }
    if (!std::isfinite(v)) Fail(n, key_path, "must be a finite number, got '" + n.Scalar() + "'");
    return v;
  }

  // A list of [a, b, ...] rows of `width` numbers.
  std::vector<std::vector<double>> Rows(const std::string& key, size_t width,
                                        const char* shape) const {
    const YAML::Node n = Get(key);
    if (!n.IsSequence()) Fail(n, Key(key), std::string("expected a list of ") + shape);
    std::vector<std::vector<double>> rows;
    for (size_t i = 0; i < n.size(); ++i) {
      const std::string at = Key(key) + "[" + std::to_string(i) + "]";
      const YAML::Node row = n[i];
      if (!row.IsSequence() || row.size() != width) Fail(row, at, std::string("expected ") + shape);
      std::vector<double> r;
      for (size_t k = 0; k < width; ++k) r.push_back(ScalarNumber(row[k], at));
      rows.push_back(r);
    }
    return rows;
  }
  core::Polygon2d Points(const std::string& key) const {
    core::Polygon2d pts;
    for (const auto& r : Rows(key, 2, "[x_m, y_m]")) pts.emplace_back(r[0], r[1]);
    return pts;
  }

 private:
  YAML::Node node_;
  std::string file_, path_;
};

std::vector<MapReader> Items(const MapReader& parent, const std::string& key,
                             const std::vector<std::string>& allowed) {
  std::vector<MapReader> out;
  if (!parent.Has(key)) return out;
  const YAML::Node n = parent.Get(key);
  if (n.IsNull()) return out;
  if (!n.IsSequence()) parent.Fail(n, parent.Key(key), "expected a list");
  for (size_t i = 0; i < n.size(); ++i) {
    out.emplace_back(n[i], parent.file(), parent.Key(key) + "[" + std::to_string(i) + "]", allowed);
  }
  return out;
}

std::vector<PathPoint> ReadPath(const MapReader& r, double max_speed_mps) {
  const auto rows = r.Rows("path", 3, "[t_s, x_m, y_m]");
  const YAML::Node n = r.Get("path");
  if (rows.empty()) r.Fail(n, r.Key("path"), "needs at least one point");
  std::vector<PathPoint> path;
  for (size_t i = 0; i < rows.size(); ++i) {
    const PathPoint p{rows[i][0], {rows[i][1], rows[i][2]}};
    if (i > 0) {
      const std::string at = r.Key("path") + "[" + std::to_string(i) + "]";
      const PathPoint& q = path.back();
      if (!(p.t_s > q.t_s)) {
        std::ostringstream s;
        s << "time " << p.t_s << " s is not after the previous point's " << q.t_s << " s";
        r.Fail(n[i], at, s.str());
      }
      const double speed = core::Norm(p.position_m - q.position_m) / (p.t_s - q.t_s);
      if (speed > max_speed_mps) {
        std::ostringstream s;
        s << "implies " << speed << " m/s from the previous point (more than " << max_speed_mps
          << " m/s)";
        r.Fail(n[i], at, s.str());
      }
    }
    path.push_back(p);
  }
  return path;
}

}  // namespace

std::optional<cv::Point2d> PathPosition(const std::vector<PathPoint>& path, double t_s) {
  constexpr double kEps = 1e-9;
  if (path.empty() || t_s < path.front().t_s - kEps || t_s > path.back().t_s + kEps) {
    return std::nullopt;
  }
  if (t_s <= path.front().t_s) return path.front().position_m;
  for (size_t i = 1; i < path.size(); ++i) {
    if (t_s <= path[i].t_s) {
      const PathPoint &a = path[i - 1], &b = path[i];
      const double u = (t_s - a.t_s) / (b.t_s - a.t_s);
      return a.position_m + u * (b.position_m - a.position_m);
    }
  }
  return path.back().position_m;
}

Scenario ParseScenario(const YAML::Node& root, const std::string& file) {
  if (!root || root.IsNull()) throw core::Error(file + ": empty file");
  const MapReader top(root, file, "",
                      {"name", "description", "rate_hz", "noise_m", "seed", "site", "signals",
                       "pedestrians", "vehicles", "expect"});
  Scenario s;
  s.file = file;
  s.name = top.String("name");
  if (top.Has("description")) s.description = top.String("description");
  s.rate_hz = top.Number("rate_hz");
  if (s.rate_hz <= 0 || s.rate_hz > 1000) {
    top.Fail(top.Get("rate_hz"), "rate_hz", "must be in (0, 1000] Hz");
  }
  if (top.Has("noise_m")) {
    s.noise_m = top.Number("noise_m");
    if (s.noise_m < 0 || s.noise_m > 5)
      top.Fail(top.Get("noise_m"), "noise_m", "must be in [0, 5]");
  }
  if (top.Has("seed")) {
    const int64_t seed = top.Integer("seed");
    if (seed < 0) top.Fail(top.Get("seed"), "seed", "must not be negative");
    s.seed = static_cast<uint64_t>(seed);
  }

  const MapReader site(top.Get("site"), file, "site", {"crosswalks", "roads", "lanes"});
  auto group_of = [](const MapReader& r) -> std::optional<int> {
    if (!r.Has("signal_group")) return std::nullopt;
    const int64_t g = r.Integer("signal_group");
    if (g < 0 || g > 255) {
      r.Fail(r.Get("signal_group"), r.Key("signal_group"), "must be in 0..255 (SignalGroupID)");
    }
    return static_cast<int>(g);
  };
  for (const auto& r : Items(site, "crosswalks", {"id", "polygon_m", "signal_group"})) {
    s.site.crosswalks.push_back({r.String("id"), r.Points("polygon_m"), group_of(r)});
  }
  for (const auto& r : Items(site, "roads", {"id", "polygon_m"})) {
    s.site.roads.push_back({r.String("id"), r.Points("polygon_m")});
  }
  for (const auto& r :
       Items(site, "lanes",
             {"id", "centerline_m", "width_m", "next", "signal_group", "stop_line_m"})) {
    Lane lane;
    lane.id = r.String("id");
    lane.centerline_m = r.Points("centerline_m");
    if (r.Has("width_m")) lane.width_m = r.Number("width_m");
    if (r.Has("next")) {
      const YAML::Node n = r.Get("next");
      if (!n.IsSequence()) r.Fail(n, r.Key("next"), "expected a list of lane ids");
      for (size_t i = 0; i < n.size(); ++i) {
        if (!n[i].IsScalar() || n[i].Scalar().empty()) {
          r.Fail(n[i], r.Key("next") + "[" + std::to_string(i) + "]", "expected a lane id");
        }
        lane.next.push_back(n[i].Scalar());
      }
    }
    lane.signal_group = group_of(r);
    if (r.Has("stop_line_m")) {
      lane.stop_line_m = r.Points("stop_line_m");
      if (lane.stop_line_m.size() != 2) {
        r.Fail(r.Get("stop_line_m"), r.Key("stop_line_m"), "expected two points [[x, y], [x, y]]");
      }
    }
    s.site.lanes.push_back(lane);
  }

  // The signal plan: per group its phases [[t_s, state], ...], times increasing.
  if (top.Has("signals") && !top.Get("signals").IsNull()) {
    std::vector<int> groups;
    for (const auto& r : Items(top, "signals", {"group", "phases"})) {
      const int64_t g = r.Integer("group");
      if (g < 0 || g > 255) r.Fail(r.Get("group"), r.Key("group"), "must be in 0..255");
      if (s.signals.phases.count(static_cast<int>(g))) {
        r.Fail(r.Get("group"), r.Key("group"), "group " + std::to_string(g) + " is defined twice");
      }
      const YAML::Node ph = r.Get("phases");
      if (!ph.IsSequence() || ph.size() == 0) {
        r.Fail(ph, r.Key("phases"), "expected a list of [t_s, red | amber | green]");
      }
      auto& list = s.signals.phases[static_cast<int>(g)];
      for (size_t i = 0; i < ph.size(); ++i) {
        const std::string at = r.Key("phases") + "[" + std::to_string(i) + "]";
        if (!ph[i].IsSequence() || ph[i].size() != 2 || !ph[i][1].IsScalar()) {
          r.Fail(ph[i], at, "expected [t_s, red | amber | green]");
        }
        const double t = r.ScalarNumber(ph[i][0], at);
        const auto state = ParseSignalState(ph[i][1].Scalar());
        if (!state) {
          r.Fail(ph[i][1], at, "state '" + ph[i][1].Scalar() + "' is not red, amber or green");
        }
        if (!list.empty() && !(t > list.back().first)) {
          r.Fail(ph[i], at, "time is not after the previous phase's");
        }
        list.emplace_back(t, *state);
      }
      groups.push_back(static_cast<int>(g));
    }
    s.site.signal_groups = groups;
  } else {
    s.site.signal_groups = std::vector<int>{};  // a scenario defines every group it uses
  }
  // Lane graph and signal keys first, to name the line of the offending key.
  if (const auto p = FindLaneGraphProblem(s.site)) {
    YAML::Node at = site.node();
    std::string rest = p->key;
    while (!rest.empty()) {  // "lanes[1].next[0]" -> site["lanes"][1]["next"][0]
      const size_t dot = rest.find('.');
      const std::string part = rest.substr(0, dot);
      rest = dot == std::string::npos ? "" : rest.substr(dot + 1);
      const size_t br = part.find('[');
      const YAML::Node child = at[part.substr(0, br)];
      if (!child) break;
      at = child;
      if (br != std::string::npos) {
        const YAML::Node item = at[std::stoul(part.substr(br + 1))];
        if (!item) break;
        at = item;
      }
    }
    site.Fail(at, "site." + p->key, p->what);
  }
  try {
    ValidateSiteGeometry(s.site, "site");
  } catch (const core::Error& e) {
    throw core::Error(file + ": " + e.what());
  }

  if (!top.Has("pedestrians")) top.Get("pedestrians");  // reports the missing key
  if (!top.Has("vehicles")) top.Get("vehicles");
  std::set<int64_t> ped_ids, veh_ids;
  for (const auto& r : Items(top, "pedestrians", {"id", "path", "p_cross"})) {
    ScenarioPedestrian p;
    p.id = r.Integer("id");
    if (!ped_ids.insert(p.id).second) r.Fail(r.Get("id"), r.Key("id"), "id used twice");
    p.path = ReadPath(r, kMaxPedestrianSpeedMps);
    if (r.Has("p_cross")) {
      const auto rows = r.Rows("p_cross", 2, "[t_s, p]");
      const YAML::Node n = r.Get("p_cross");
      for (size_t i = 0; i < rows.size(); ++i) {
        const std::string at = r.Key("p_cross") + "[" + std::to_string(i) + "]";
        if (rows[i][1] < 0 || rows[i][1] > 1) r.Fail(n[i], at, "p must be in [0, 1]");
        if (i > 0 && !(rows[i][0] > rows[i - 1][0])) {
          r.Fail(n[i], at, "time is not after the previous entry's");
        }
        p.p_cross.emplace_back(rows[i][0], rows[i][1]);
      }
    }
    s.pedestrians.push_back(p);
  }
  for (const auto& r : Items(top, "vehicles", {"id", "path", "length_m", "width_m", "indicator"})) {
    ScenarioVehicle v;
    v.id = r.Integer("id");
    if (!veh_ids.insert(v.id).second) r.Fail(r.Get("id"), r.Key("id"), "id used twice");
    v.path = ReadPath(r, kMaxVehicleSpeedMps);
    for (const char* key : {"length_m", "width_m"}) {
      if (!r.Has(key)) continue;
      const double d = r.Number(key);
      if (d <= 0 || d > 30) r.Fail(r.Get(key), r.Key(key), "must be in (0, 30] metres");
      (std::string(key) == "length_m" ? v.length_m : v.width_m) = d;
    }
    if (r.Has("indicator")) {
      v.indicator = ParseIndicator(r.String("indicator"));
      if (!v.indicator) {
        r.Fail(r.Get("indicator"), r.Key("indicator"),
               "'" + r.String("indicator") + "' is not left, right or none");
      }
    }
    s.vehicles.push_back(v);
  }

  const MapReader ex(top.Get("expect"), file, "expect",
                     {"warn", "pedestrian", "vehicle", "by_s", "conflict_s"});
  s.expect.warn = ex.Bool("warn");
  if (s.expect.warn) {
    s.expect.pedestrian = ex.Integer("pedestrian");
    s.expect.vehicle = ex.Integer("vehicle");
    s.expect.by_s = ex.Number("by_s");
  } else {
    if (ex.Has("pedestrian")) s.expect.pedestrian = ex.Integer("pedestrian");
    if (ex.Has("vehicle")) s.expect.vehicle = ex.Integer("vehicle");
    if (ex.Has("by_s")) s.expect.by_s = ex.Number("by_s");
  }
  if (ex.Has("conflict_s")) s.expect.conflict_s = ex.Number("conflict_s");
  if (s.expect.pedestrian && !ped_ids.count(*s.expect.pedestrian)) {
    ex.Fail(ex.Get("pedestrian"), "expect.pedestrian",
            "no pedestrian with id " + std::to_string(*s.expect.pedestrian));
  }
  if (s.expect.vehicle && !veh_ids.count(*s.expect.vehicle)) {
    ex.Fail(ex.Get("vehicle"), "expect.vehicle",
            "no vehicle with id " + std::to_string(*s.expect.vehicle));
  }
  return s;
}

Scenario LoadScenario(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::Error(path + ": cannot open the scenario file");
  YAML::Node root;
  try {
    root = YAML::Load(in);
  } catch (const YAML::Exception& e) {
    throw core::Error(path + ": YAML syntax error at line " + std::to_string(e.mark.line + 1) +
                      ": " + e.msg);
  }
  return ParseScenario(root, path);
}

}  // namespace p2cws::warn
