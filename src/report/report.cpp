#include "report/report.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"

namespace p2cws::report {
namespace {

namespace fs = std::filesystem;

constexpr double kKmhPerMps = 3.6;

std::string Fixed(const std::optional<double>& v, int decimals, double scale = 1) {
  if (!v) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, *v * scale);
  return buf;
}

// A file-name-safe form of an id: letters, digits, '-' and '_' kept, the rest '_'.
std::string Safe(const std::string& s) {
  std::string out;
  for (char c : s) {
    out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  }
  return out.empty() ? "_" : out;
}

void WriteFile(const fs::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  f.close();
  if (!f) throw core::Error(path.string() + ": cannot write");
}

std::string Join(const std::set<std::string>& items) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : ", ") + i;
  return s;
}

struct Figure {
  std::string file;
  std::string caption;
};

// The clip's path (relative to its database) as a link from the report folder.
std::string ClipLink(const ConflictRow& c, const fs::path& out_dir) {
  if (!c.clip || c.clip->empty()) return "";
  std::error_code ec;
  const fs::path clip = fs::absolute(fs::path(c.source).parent_path() / *c.clip, ec);
  if (ec) return *c.clip;
  const fs::path rel = fs::proximate(clip, fs::absolute(out_dir), ec);
  return ec ? clip.string() : rel.generic_string();
}

std::string RangeText(const TimeRange& range, const ConflictData& data) {
  if (range.has_from() || range.has_to()) {
    return (range.has_from() ? FormatUtc(range.from_unix_ms) : std::string("the beginning")) +
           " to " + (range.has_to() ? FormatUtc(range.to_unix_ms) : std::string("the end")) +
           " (end excluded)";
  }
  if (data.conflicts.empty()) return "all rows (none)";
  return "all rows: first conflict " + FormatUtc(data.conflicts.front().start_unix_ms) + ", last " +
         FormatUtc(data.conflicts.back().start_unix_ms);
}

}  // namespace

ReportSummary WriteReport(const ReportOptions& options) {
  if (options.sqlite_paths.empty() && options.postgres_uri.empty()) {
    throw core::Error("no database: give --db FILE.sqlite (one or more) or --postgres URI");
  }
  ConflictData data;
  if (!options.postgres_uri.empty()) Merge(data, LoadPostgres(options.postgres_uri, options.range));
  for (const auto& path : options.sqlite_paths) Merge(data, LoadSqlite(path, options.range));
  return WriteReportFor(data, options);
}

ReportSummary WriteReportFor(const ConflictData& data, const ReportOptions& options) {
  const fs::path out(options.out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) {
    throw core::Error("--out " + options.out_dir + ": cannot create the folder (" + ec.message() +
                      ")");
  }
  const FigureConfig& fc = options.figures;
  ReportSummary summary;
  summary.conflicts = static_cast<int>(data.conflicts.size());
  summary.by_level = CountByLevel(data.conflicts);
  summary.count_rows = data.counts.size();
  summary.cameras = data.cameras.size();
  summary.duplicates_dropped = data.duplicates_dropped;

  // --- the charts ---
  std::vector<Figure> figures;
  const auto chart = [&](const std::string& file, const std::string& svg,
                         const std::string& caption) {
    WriteFile(out / file, svg);
    figures.push_back({file, caption});
  };
  chart("conflicts_by_hour.svg", HourOfDaySvg(CountByHourAndLevel(data.conflicts)),
        "Conflicts per hour of day (UTC, by start time), stacked by the highest level reached.");
  const Histogram pet =
      MakeHistogram(data.conflicts, &ConflictRow::pet_s, 0, fc.pet_max_s, fc.pet_bin_s);
  chart("pet_histogram.svg",
        HistogramFigureSvg(pet, "Post-encroachment time (PET)", "PET (s)", " s", fc.pet_markers),
        "PET per conflict (observed, else the smallest predicted), " +
            std::to_string(pet.bins.size()) +
            " bins; dashed: 1 s = the warning engine's serious-conflict PET (pet_serious_s, "
            "docs/WARNINGS.md), 1.5 s = the FHWA SSAM default conflict threshold.");
  const Histogram ttc =
      MakeHistogram(data.conflicts, &ConflictRow::min_ttc_s, 0, fc.ttc_max_s, fc.ttc_bin_s);
  chart("ttc_histogram.svg",
        HistogramFigureSvg(ttc, "Smallest time to conflict (min_ttc_s)", "TTC (s)", " s",
                           fc.ttc_markers),
        "The smallest vehicle time to the conflict point over each conflict's events; dashed: "
        "1.5 s = the FHWA SSAM default TTC threshold.");
  chart("severity_by_crosswalk.svg",
        CategorySvg(CountByCrosswalk(data.conflicts), "Conflicts by crosswalk", "crosswalk"),
        "Conflicts per crosswalk of the conflict point ((none): on no crosswalk), by level.");
  chart("severity_by_maneuver.svg",
        CategorySvg(CountByManeuver(data.conflicts), "Conflicts by vehicle maneuver", "maneuver"),
        "Conflicts per vehicle maneuver (its heading change over the conflict), by level.");
  chart("volumes_15min.svg", VolumesSvg(VolumesPer15Min(data.counts)),
        "Distinct pedestrians and vehicles per 15 minutes in the whole camera views "
        "(counts_15min, crosswalk_id = ''), summed over cameras and RSUs; gaps: no row.");

  // --- the heatmaps, one pair per camera ---
  std::map<std::pair<std::string, std::string>, std::vector<HeatPoint>> points;
  int without_point = 0;
  for (const auto& c : data.conflicts) {
    if (!c.point_x_m || !c.point_y_m) {
      ++without_point;
      continue;
    }
    points[{c.rsu_id, c.camera}].push_back(
        {{*c.point_x_m, *c.point_y_m}, LevelIndex(c.max_level).value_or(0)});
  }
  std::map<std::pair<std::string, std::string>, const CameraRow*> cameras;
  for (const auto& cam : data.cameras) cameras[{cam.rsu_id, cam.camera}] = &cam;
  for (const auto& [key, pts] : points) cameras.emplace(key, nullptr);
  std::set<std::string> stems;
  std::vector<std::string> page_notes;
  if (cameras.empty())
    page_notes.emplace_back("No cameras rows and no conflict points: no heatmap.");
  for (const auto& [key, cam] : cameras) {
    std::string stem = "heatmap_" + Safe(key.first) + "_" + Safe(key.second);
    for (int i = 2; !stems.insert(stem).second; ++i) stem += "_" + std::to_string(i);
    const auto it = points.find(key);
    const std::vector<HeatPoint> none;
    const CameraHeatmaps h = WriteCameraHeatmaps(cam, it != points.end() ? it->second : none,
                                                 out.string(), stem, options.heatmap);
    const std::string who = "RSU " + key.first + ", camera " + key.second;
    std::string missing;
    for (const auto& n : h.notes) missing += (missing.empty() ? "" : "; ") + n;
    if (!missing.empty()) page_notes.push_back(who + ": " + missing + ".");
    if (!h.image_png.empty()) {
      figures.push_back({h.image_png, who + ": conflict points (" +
                                          std::to_string(h.points_on_image) +
                                          " in view) on the camera image, density heatmap, "
                                          "crosswalks outlined; dots coloured by level."});
    }
    figures.push_back(
        {h.bev_png, who + ": bird's-eye view (x east, y north) of the conflict points (" +
                        std::to_string(h.points_on_bev) + "), density heatmap, crosswalks and " +
                        "lanes" +
                        (h.image_png.empty() ? ""
                                             : ", the camera image warped by its "
                                               "ground plane") +
                        "."});
  }
  if (without_point > 0) {
    page_notes.push_back(std::to_string(without_point) +
                         " conflicts have no conflict point and are not on the heatmaps.");
  }
  summary.notes = page_notes;
  for (const auto& f : figures) summary.figure_files.push_back(f.file);

  // --- the page ---
  std::set<std::string> rsus, camera_names;
  for (const auto& c : data.conflicts) rsus.insert(c.rsu_id), camera_names.insert(c.camera);
  for (const auto& c : data.cameras) rsus.insert(c.rsu_id), camera_names.insert(c.camera);
  for (const auto& c : data.counts) rsus.insert(c.rsu_id);
  int64_t pedestrians = 0, vehicles = 0;
  for (const auto& c : data.counts) {
    if (c.crosswalk_id.empty()) pedestrians += c.pedestrians, vehicles += c.vehicles;
  }
  const auto esc = [](const std::string& s) { return XmlEscape(s); };
  const std::string title =
      "P2CWS conflict report — " + (rsus.empty() ? std::string("no RSU") : "RSU " + Join(rsus));
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
    << esc(title) << "</title>\n<style>\n"
    << "body{font-family:sans-serif;margin:24px;max-width:1000px;color:#222}\n"
    << "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;"
       "padding:3px 7px;text-align:right}th{background:#f0f0f0}td.l{text-align:left}\n"
    << "figure{margin:18px 0}figure img{max-width:100%;border:1px solid #ddd}"
       "figcaption{font-size:13px;color:#444}\n"
    << ".advisory{background:#fff3b0}.warning{background:#ffd8a8}.imminent{background:#ffb3b3}\n"
    << "</style>\n</head>\n<body>\n<h1>" << esc(title) << "</h1>\n";
  h << "<p>Time range: " << esc(RangeText(options.range, data))
    << ". Cameras: " << esc(camera_names.empty() ? "none" : Join(camera_names)) << ". Databases: ";
  for (size_t i = 0; i < data.sources.size(); ++i) {
    h << (i > 0 ? ", " : "") << "<code>" << esc(data.sources[i]) << "</code>";
  }
  h << ".</p>\n";
  if (data.duplicates_dropped > 0) {
    h << "<p>" << data.duplicates_dropped
      << " rows were in more than one database and are counted once.</p>\n";
  }
  if (data.conflicts.empty()) h << "<p><strong>No conflicts in this range.</strong></p>\n";
  h << "<h2>Key numbers</h2>\n<table>\n<tr><th>conflicts</th>";
  for (const char* l : kLevelNames) h << "<th>" << l << "</th>";
  h << "<th>median PET (s)</th><th>median TTC (s)</th><th>pedestrians</th><th>vehicles</th>"
       "</tr>\n<tr><td>"
    << summary.conflicts << "</td>";
  for (int n : summary.by_level) h << "<td>" << n << "</td>";
  h << "<td>" << Fixed(Median(data.conflicts, &ConflictRow::pet_s), 2) << "</td><td>"
    << Fixed(Median(data.conflicts, &ConflictRow::min_ttc_s), 2) << "</td><td>" << pedestrians
    << "</td><td>" << vehicles << "</td></tr>\n</table>\n";
  h << "<p style=\"font-size:13px\">Pedestrians and vehicles: the sums of the 15-minute counts of "
       "the whole camera views (a road user seen in two intervals counts twice).</p>\n";
  if (!page_notes.empty()) {
    h << "<h2>Not drawn</h2>\n<ul>\n";
    for (const auto& n : page_notes) h << "<li>" << esc(n) << "</li>\n";
    h << "</ul>\n";
  }
  h << "<h2>Figures</h2>\n";
  for (const auto& f : figures) {
    h << "<figure><img src=\"" << esc(f.file) << "\" alt=\"" << esc(f.file) << "\"><figcaption>"
      << esc(f.caption) << "</figcaption></figure>\n";
  }
  const auto severe = MostSevere(data.conflicts, options.most_severe_rows);
  h << "<h2>The " << options.most_severe_rows << " most severe conflicts</h2>\n";
  h << "<p style=\"font-size:13px\">Highest level first, then smallest PET, smallest TTC, "
       "smallest gap.</p>\n";
  if (severe.empty()) {
    h << "<p>No conflicts in this range.</p>\n";
  } else {
    h << "<table>\n<tr><th>start (UTC)</th><th>RSU</th><th>camera</th><th>id</th><th>level</th>"
         "<th>PET (s)</th><th>TTC (s)</th><th>gap (m)</th><th>vehicle</th><th>km/h</th>"
         "<th>maneuver</th><th>crosswalk</th><th>clip</th></tr>\n";
    for (const ConflictRow* c : severe) {
      const std::string clip = ClipLink(*c, out);
      h << "<tr class=\"" << esc(c->max_level) << "\"><td class=\"l\">"
        << esc(FormatUtc(c->start_unix_ms)) << "</td><td class=\"l\">" << esc(c->rsu_id)
        << "</td><td class=\"l\">" << esc(c->camera) << "</td><td>" << c->conflict_id
        << "</td><td class=\"l\">" << esc(c->max_level) << "</td><td>" << Fixed(c->pet_s, 2)
        << "</td><td>" << Fixed(c->min_ttc_s, 2) << "</td><td>" << Fixed(c->min_distance_m, 2)
        << "</td><td class=\"l\">" << esc(c->vehicle_class + " (" + c->vehicle_source + ")")
        << "</td><td>" << Fixed(c->vehicle_speed_mps, 0, kKmhPerMps) << "</td><td class=\"l\">"
        << esc(c->maneuver) << "</td><td class=\"l\">" << esc(c->crosswalk_id.value_or("–"))
        << "</td><td class=\"l\">"
        << (clip.empty() ? std::string("–") : "<a href=\"" + esc(clip) + "\">clip</a>")
        << "</td></tr>\n";
    }
    h << "</table>\n";
  }
  h << "<p style=\"font-size:12px;color:#666\">Written by <code>p2cws report</code>; every "
       "figure's query is in docs/ANALYTICS.md, \"The report\".</p>\n</body>\n</html>\n";
  summary.html_path = (out / "report.html").string();
  WriteFile(summary.html_path, h.str());
  return summary;
}

}  // namespace p2cws::report
