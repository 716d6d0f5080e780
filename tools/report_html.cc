#include "tools/report_html.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "core/check.h"
#include "core/xml_escape.h"
#include "scene/colmap_io.h"
#include "tools/svg_plot.h"

namespace psfm::report {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const char* const kClusterPalette[] = {"#1f77b4", "#aec7e8", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
                                       "#e377c2", "#17becf", "#bcbd22", "#7f7f7f", "#393b79", "#637939"};
constexpr int kClusterPaletteSize = 12;

std::string Escape(const std::string& s) { return EscapeXml(s); }

std::string Fmt(double v, int decimals = 3) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

json ReadJsonIfPresent(const fs::path& path) {
  if (!fs::exists(path)) return json();
  std::ifstream in(path);
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw InputError(path.string() + ": malformed JSON (" + e.what() + ")");
  }
}

// Value of run[key] (or run["summary"][key]) as a display string, "n/a" when absent.
std::string RunValue(const json& run, const std::string& key, int decimals = 3) {
  const json* v = nullptr;
  if (!run.is_object()) return "n/a";
  if (run.contains(key)) v = &run[key];
  for (const char* group : {"table2", "summary"})
    if (v == nullptr && run.contains(group) && run[group].is_object() && run[group].contains(key)) v = &run[group][key];
  if (v == nullptr || v->is_null()) return "n/a";
  if (v->is_number_integer()) return std::to_string(v->get<long long>());
  if (v->is_number()) return Fmt(v->get<double>(), decimals);
  if (v->is_string()) return v->get<std::string>();
  return v->dump();
}

// World -> canvas mapping of a top view (x east right, y north up), equal axis scales.
struct TopView {
  double min_x = 0, min_y = 0, scale = 1;
  int width = 760, height = 560, margin = 24;
  static TopView Fit(const std::vector<Eigen::Vector2d>& points, int width, int height) {
    TopView v;
    v.width = width;
    v.height = height;
    if (points.empty()) return v;
    Eigen::Vector2d lo = points[0], hi = points[0];
    for (const auto& p : points) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const double sx = (width - 2.0 * v.margin) / std::max(1e-9, hi.x() - lo.x());
    const double sy = (height - 2.0 * v.margin) / std::max(1e-9, hi.y() - lo.y());
    v.scale = std::min(sx, sy);
    v.min_x = lo.x();
    v.min_y = lo.y();
    return v;
  }
  double X(double x) const { return margin + (x - min_x) * scale; }
  double Y(double y) const { return height - margin - (y - min_y) * scale; }
};

// Camera centres of registered images (top view), else the fallback positions.
std::map<image_t, Eigen::Vector2d> ImagePositions(const ReportInputs& in) {
  std::map<image_t, Eigen::Vector2d> pos = in.fallback_positions;
  for (const auto& [id, image] : in.model.images)
    if (image.registered) pos[id] = ProjectionCenter(image.cam_from_world).head<2>();
  return pos;
}

std::string SvgOpen(int width, int height) {
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
    << "\" viewBox=\"0 0 " << width << " " << height << "\" style=\"background:#fff\">";
  return s.str();
}

// The match graph at the image positions. mode 0: WCDS highlighted (Fig. 9); mode 1: clusters
// coloured (Fig. 11). Returns "" when nothing can be drawn.
std::string DrawMatchGraph(const ReportInputs& in, int mode) {
  const auto pos = ImagePositions(in);
  if (pos.empty() || !in.match_graph.is_object() || !in.match_graph.contains("edges")) return "";
  std::vector<Eigen::Vector2d> pts;
  for (const auto& kv : pos) pts.push_back(kv.second);
  const TopView view = TopView::Fit(pts, 560, 440);
  std::ostringstream s;
  s << SvgOpen(view.width, view.height);
  double max_w = 1e-12;
  for (const auto& e : in.match_graph["edges"]) max_w = std::max(max_w, e.value("weight", 0.0));
  for (const auto& e : in.match_graph["edges"]) {
    const image_t a = e.value("image_id1", 0u), b = e.value("image_id2", 0u);
    auto ia = pos.find(a), ib = pos.find(b);
    if (ia == pos.end() || ib == pos.end()) continue;
    const double w = e.value("weight", 0.0) / max_w;
    s << "<line x1=\"" << Fmt(view.X(ia->second.x()), 1) << "\" y1=\"" << Fmt(view.Y(ia->second.y()), 1)
      << "\" x2=\"" << Fmt(view.X(ib->second.x()), 1) << "\" y2=\"" << Fmt(view.Y(ib->second.y()), 1)
      << "\" stroke=\"#555\" stroke-opacity=\"" << Fmt(0.05 + 0.6 * w * w, 2) << "\" stroke-width=\"0.8\"/>";
  }
  const std::set<image_t> wcds(in.wcds_images.begin(), in.wcds_images.end());
  std::map<image_t, int> cluster_of;
  for (size_t c = 0; c < in.clusters.size(); ++c)
    for (image_t id : in.clusters[c]) cluster_of[id] = static_cast<int>(c);
  for (const auto& [id, p] : pos) {
    std::string fill = "#9ecae1";
    double r = 3;
    if (mode == 0 && wcds.count(id)) {
      fill = "#d62728";
      r = 4.5;
    } else if (mode == 1) {
      auto it = cluster_of.find(id);
      fill = it == cluster_of.end() ? "#bbbbbb" : kClusterPalette[it->second % kClusterPaletteSize];
    }
    s << "<circle cx=\"" << Fmt(view.X(p.x()), 1) << "\" cy=\"" << Fmt(view.Y(p.y()), 1) << "\" r=\"" << r
      << "\" fill=\"" << fill << "\" stroke=\"#222\" stroke-width=\"0.4\"><title>image " << id << "</title></circle>";
  }
  s << "</svg>";
  return s.str();
}

// Top view of the sparse cloud (coloured by point colour, subsampled) with the cameras.
std::string DrawTopView(const Reconstruction& model) {
  if (model.points3D.empty()) return "";
  std::vector<Eigen::Vector2d> pts;
  std::vector<const Point3D*> points;
  for (const auto& kv : model.points3D) points.push_back(&kv.second);
  const size_t step = std::max<size_t>(1, points.size() / 20000);
  for (size_t i = 0; i < points.size(); i += step) pts.push_back(points[i]->xyz.head<2>());
  // Frame: the cameras and the 2nd..98th percentile of the points, so a few far-away
  // (badly conditioned) points do not shrink the cloud to a dot; points outside are clipped.
  std::vector<Eigen::Vector2d> all;
  for (const auto& kv : model.images)
    if (kv.second.registered) all.push_back(ProjectionCenter(kv.second.cam_from_world).head<2>());
  for (int axis = 0; axis < 2; ++axis) {
    std::vector<double> v;
    for (const auto& p : pts) v.push_back(p[axis]);
    std::sort(v.begin(), v.end());
    Eigen::Vector2d lo = all.empty() ? pts[0] : all[0], hi = lo;
    lo[axis] = v[v.size() * 2 / 100];
    hi[axis] = v[v.size() * 98 / 100];
    all.push_back(lo);
    all.push_back(hi);
  }
  const TopView view = TopView::Fit(all, 760, 560);
  std::ostringstream s;
  s << SvgOpen(view.width, view.height);
  for (size_t i = 0, k = 0; i < points.size(); i += step, ++k) {
    const auto& c = points[i]->color;
    char col[16];
    std::snprintf(col, sizeof(col), "#%02x%02x%02x", c[0], c[1], c[2]);
    const bool black = c[0] == 0 && c[1] == 0 && c[2] == 0;
    const double px = view.X(pts[k].x()), py = view.Y(pts[k].y());
    if (px < 0 || py < 0 || px > view.width || py > view.height) continue;
    s << "<rect x=\"" << Fmt(view.X(pts[k].x()), 1) << "\" y=\"" << Fmt(view.Y(pts[k].y()), 1)
      << "\" width=\"1.6\" height=\"1.6\" fill=\"" << (black ? "#4a6fa5" : col) << "\"/>";
  }
  for (const auto& [id, image] : model.images) {
    if (!image.registered) continue;
    const Eigen::Vector3d c = ProjectionCenter(image.cam_from_world);
    s << "<circle cx=\"" << Fmt(view.X(c.x()), 1) << "\" cy=\"" << Fmt(view.Y(c.y()), 1)
      << "\" r=\"2.6\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"1\"><title>" << Escape(image.name)
      << "</title></circle>";
  }
  s << "</svg>";
  return s.str();
}

std::string StageCharts(const json& run) {
  if (!run.is_object() || !run.contains("stages") || !run["stages"].is_array() || run["stages"].empty()) return "";
  plot::Chart time_chart, mem_chart;
  time_chart.title = "Wall time per stage";
  time_chart.y_label = "seconds";
  mem_chart.title = "Peak memory per stage";
  mem_chart.y_label = "MiB";
  plot::Series t{"time", plot::SeriesStyle::kBar, {}, {}, "#1f77b4"};
  plot::Series m{"peak memory", plot::SeriesStyle::kBar, {}, {}, "#ff7f0e"};
  for (const auto& st : run["stages"]) {
    time_chart.categories.push_back(st.value("name", std::string("?")));
    t.y.push_back(st.value("time_s", 0.0));
    m.y.push_back(st.value("peak_memory_bytes", 0.0) / (1024.0 * 1024.0));
  }
  mem_chart.categories = time_chart.categories;
  time_chart.series.push_back(t);
  mem_chart.series.push_back(m);
  time_chart.x_label = mem_chart.x_label = "stage";
  return plot::RenderSvg(time_chart) + plot::RenderSvg(mem_chart);
}

std::string ErrorCharts(const Reconstruction& model) {
  if (model.points3D.empty()) return "";
  // Histogram of per-observation reprojection errors, 0.1 px bins up to 3 px (last bin: more).
  constexpr int kBins = 30;
  std::vector<double> hist(kBins, 0.0);
  std::map<image_t, std::pair<int, double>> per_image;  // observations, error sum
  for (const auto& kv : model.points3D) {
    for (const auto& el : kv.second.track) {
      const double e = ReprojectionError(model, kv.second, el);
      if (!std::isfinite(e)) continue;
      hist[std::min(kBins - 1, static_cast<int>(e / 0.1))] += 1;
      auto& pi = per_image[el.image_id];
      pi.first += 1;
      pi.second += e;
    }
  }
  plot::Chart h;
  h.title = "Reprojection error histogram";
  h.x_label = "error (px), 0.1 px bins; last bin: >= 2.9 px";
  h.y_label = "observations";
  for (int b = 0; b < kBins; ++b) h.categories.push_back(b % 5 == 0 ? Fmt(b * 0.1, 1) : "");
  h.series.push_back({"observations", plot::SeriesStyle::kBar, {}, hist, "#2ca02c"});
  plot::Chart per;
  per.title = "Per-image observations and mean reprojection error";
  per.x_label = "image (by id)";
  per.y_label = "observations / 1000, error (px)";
  plot::Series obs{"observations / 1000", plot::SeriesStyle::kScatter, {}, {}, "#1f77b4"};
  plot::Series err{"mean error (px)", plot::SeriesStyle::kScatter, {}, {}, "#d62728"};
  for (const auto& [id, v] : per_image) {
    obs.x.push_back(id);
    obs.y.push_back(v.first / 1000.0);
    err.x.push_back(id);
    err.y.push_back(v.second / std::max(1, v.first));
  }
  per.series = {obs, err};
  return plot::RenderSvg(h) + plot::RenderSvg(per);
}

std::string CheckPointCharts(const json& run) {
  const json* g = nullptr;
  if (run.is_object() && run.contains("georef")) g = &run["georef"];
  if (g == nullptr || !g->is_object() || !g->contains("check_points") || (*g)["check_points"].empty()) return "";
  std::string out;
  const char* axes[] = {"x", "y", "z"};
  const char* colors[] = {"#1f77b4", "#2ca02c", "#d62728"};
  for (int a = 0; a < 3; ++a) {
    plot::Chart c;
    c.title = std::string("Check-point residual ") + static_cast<char>(std::toupper(axes[a][0]));
    c.y_label = "residual (m)";
    plot::Series s{std::string("d") + axes[a], plot::SeriesStyle::kBar, {}, {}, colors[a]};
    for (const auto& cp : (*g)["check_points"]) {
      if (!cp.contains("residual_m")) continue;  // not triangulated
      c.categories.push_back(cp.value("name", std::string("?")));
      s.y.push_back(cp["residual_m"][a].get<double>());
    }
    c.series.push_back(s);
    c.width_px = 460;
    c.height_px = 320;
    out += plot::RenderSvg(c);
  }
  return out;
}

// Control points flagged as outliers by geo-referencing (far off the others after the BA).
std::string FlaggedControlPoints(const json& run) {
  if (!run.is_object() || !run.contains("georef") || !run["georef"].is_object()) return "";
  const json& g = run["georef"];
  if (!g.contains("control_points") || !g["control_points"].is_array()) return "";
  std::ostringstream s;
  size_t n = 0;
  for (const auto& cp : g["control_points"]) {
    if (!cp.is_object() || !cp.value("flagged", false)) continue;
    if (n++ == 0)
      s << "<p class=\"flagged\"><b>Control points flagged as outliers</b> (far off a similarity fitted robustly "
           "to the control points: a wrong surveyed coordinate or image measurement; "
        << (g.value("refit_without_flagged", false) ? "left out of the adjustment"
                                                    : "kept, the model may be distorted")
        << ")</p><table><tr><th>control point</th><th>residual (m)</th></tr>";
    double norm = 0;
    if (cp.contains("residual_m") && cp["residual_m"].is_array() && cp["residual_m"].size() == 3)
      for (int a = 0; a < 3; ++a) norm += cp["residual_m"][a].get<double>() * cp["residual_m"][a].get<double>();
    s << "<tr><td>" << Escape(cp.value("name", std::string("?"))) << "</td><td>"
      << (cp.contains("residual_m") ? Fmt(std::sqrt(norm), 3) : std::string("not triangulated")) << "</td></tr>";
  }
  if (n > 0) s << "</table>";
  return s.str();
}

std::string Section(const std::string& title, const std::string& body) {
  return "<section><h2>" + Escape(title) + "</h2>\n" +
         (body.empty() ? "<p class=\"missing\">Not available for this run.</p>" : body) + "\n</section>\n";
}

std::string SummaryTable(const ReportInputs& in) {
  const Reconstruction& m = in.model;
  std::ostringstream s;
  int width = 0, height = 0;
  if (!m.cameras.empty()) {
    width = m.cameras.begin()->second.width;
    height = m.cameras.begin()->second.height;
  }
  double mean_err = 0;
  {
    double sum = 0;
    size_t n = 0;
    for (const auto& kv : m.points3D)
      for (const auto& el : kv.second.track) {
        const double e = ReprojectionError(m, kv.second, el);
        if (std::isfinite(e)) sum += e, ++n;
      }
    mean_err = n ? sum / n : 0;
  }
  const std::string images = in.run.is_object() && in.run.contains("num_images")
                                 ? RunValue(in.run, "num_images")
                                 : std::to_string(m.images.size());
  const std::vector<std::pair<std::string, std::string>> rows = {
      {"images", images},
      {"cameras", std::to_string(m.cameras.size())},
      {"image size", std::to_string(width) + " x " + std::to_string(height) + " px"},
      {"registered images", std::to_string(NumRegisteredImages(m))},
      {"3D points", std::to_string(m.points3D.size())},
      {"mean track length", Fmt(MeanTrackLength(m), 2)},
      {"mean reprojection error", Fmt(mean_err, 3) + " px"},
      {"WCDS images", in.wcds_images.empty() ? "n/a" : std::to_string(in.wcds_images.size())},
      {"clusters", std::to_string(in.clusters.size())},
      {"total time", RunValue(in.run, "time_s", 1) + " s"},
  };
  s << "<table>";
  for (const auto& [k, v] : rows) s << "<tr><th>" << Escape(k) << "</th><td>" << Escape(v) << "</td></tr>";
  s << "</table>";
  return s.str();
}

std::string FailedImages(const ReportInputs& in) {
  std::ostringstream s;
  std::vector<std::pair<std::string, std::string>> failed;
  for (const char* key : {"missing_images", "unregistered"}) {
    if (!in.run.is_object() || !in.run.contains(key)) continue;
    const json& u = in.run[key];
    if (u.is_array()) {
      for (const auto& e : u) {
        std::string name = e.value("name", std::string());
        if (name.empty() && e.contains("image_id")) name = "image " + std::to_string(e["image_id"].get<long long>());
        failed.emplace_back(name, e.value("reason", std::string("")));
      }
    } else if (u.is_object()) {
      for (auto it = u.begin(); it != u.end(); ++it)
        failed.emplace_back(it.key(), it.value().is_string() ? it.value().get<std::string>() : it.value().dump());
    }
  }
  if (failed.empty()) return "<p>Every image was registered.</p>";
  s << "<table><tr><th>image</th><th>reason</th></tr>";
  for (const auto& [name, reason] : failed) s << "<tr><td>" << Escape(name) << "</td><td>" << Escape(reason) << "</td></tr>";
  s << "</table>";
  return s.str();
}

// Every merge of the run and every cluster model that did not merge, with why (report.json
// "merge": common points, similarity inliers, bidirectional errors, the loose-threshold check).
std::string MergeTable(const json& run) {
  if (!run.is_object() || !run.contains("merge") || !run["merge"].is_object()) return "";
  const json& m = run["merge"];
  std::ostringstream s;
  s << "<h3>Cluster merging</h3><table><tr><th>cluster model</th><th>result</th><th>common points</th>"
       "<th>similarity inliers</th><th>error (px)</th><th>details</th></tr>";
  for (const json& step : m.value("merges", json::array())) {
    s << "<tr><td>" << Escape(step.value("cluster", std::string())) << "</td><td>merged (round "
      << step.value("round", 0) << ")</td><td>" << step.value("common_points", 0) << "</td><td>"
      << step.value("inliers", 0) << "</td><td>rms " << Fmt(step.value("rms_error_px", 0.0), 2) << "</td><td>"
      << step.value("new_images", 0) << " new images, " << step.value("fused_points", 0) << " fused points</td></tr>";
  }
  const json details = m.value("unmerged_details", json::object());
  for (auto it = details.begin(); it != details.end(); ++it) {
    const json& d = it.value();
    s << "<tr><td>" << Escape(it.key()) << "</td><td><b>not merged</b></td><td>" << d.value("common_points", 0)
      << "</td><td>" << d.value("similarity_inliers", 0) << "</td><td>median " << Fmt(d.value("median_error_px", 0.0), 2)
      << "</td><td>" << Escape(d.value("reason", std::string())) << "</td></tr>";
  }
  s << "</table><p>" << m.value("resected_images", json::array()).size()
    << " images registered afterwards by resection into the merged model";
  if (m.value("retry_rounds", 0) > 0) s << "; " << m.value("retry_rounds", 0) << " merge retries after resection";
  s << ".</p>";
  return s.str();
}

// report.json's "intrinsics": per camera the prior (EXIF or camera file) and the final values.
std::string IntrinsicsTable(const json& run) {
  if (!run.is_object() || !run.contains("intrinsics")) return "";
  const json& in = run["intrinsics"];
  std::ostringstream s;
  s << "<p>Intrinsics: " << Escape(in.value("mode", std::string("fixed")))
    << (in.value("mode", std::string()) == "self-calibrated"
            ? " (focal, k1, k2 refined in global BAs within bounds; in parallel mode on the WCDS model "
              "first, fixed in the clusters, refined again in the final BA)"
            : " (the prior's values, as in the paper)")
    << "</p><table><tr><th>camera</th><th>size</th><th>observations</th><th>focal prior (px)</th>"
       "<th>focal final (px)</th><th>change</th><th>k1</th><th>k2</th><th>cx, cy</th><th>state</th></tr>";
  for (const json& c : in.value("cameras", json::array())) {
    const json& p = c.at("prior");
    const json& f = c.at("final");
    const std::string state = c.value("frozen", false) ? "left its bounds: prior kept"
                              : c.value("refined", false) ? "self-calibrated" : "fixed";
    s << "<tr><td>" << c.value("camera_id", 0) << "</td><td>" << c.value("width", 0) << " x " << c.value("height", 0)
      << "</td><td>" << c.value("num_observations", 0) << "</td><td>" << Fmt(p.value("focal_px", 0.0), 2) << "</td><td>"
      << Fmt(f.value("focal_px", 0.0), 2) << "</td><td>" << Fmt(c.value("focal_change_percent", 0.0), 2)
      << " %</td><td>" << Fmt(f.value("k1", 0.0), 4) << "</td><td>" << Fmt(f.value("k2", 0.0), 4) << "</td><td>"
      << Fmt(f.value("cx", 0.0), 1) << ", " << Fmt(f.value("cy", 0.0), 1) << "</td><td>" << Escape(state)
      << "</td></tr>";
  }
  s << "</table>";
  return s.str();
}

}  // namespace

std::vector<std::string> ReportSectionTitles() {
  return {"Summary", "Time and memory per stage", "Match graph and WCDS (Fig. 9)", "Clusters (Fig. 11)",
          "Sparse point cloud (top view)", "Images that failed", "Reprojection errors",
          "Check-point residuals (Fig. 15)", "Camera intrinsics"};
}

ReportInputs LoadReportInputs(const std::string& output_dir) {
  const fs::path dir(output_dir);
  if (!fs::is_directory(dir)) throw InputError(output_dir + ": not a folder");
  ReportInputs in;
  in.run = ReadJsonIfPresent(dir / "report.json");
  in.match_graph = ReadJsonIfPresent(dir / "match_graph.json");
  const json georef = ReadJsonIfPresent(dir / "georef" / "report.json");
  if (georef.is_object() && georef.contains("georef") && in.run.is_object()) in.run["georef"] = georef["georef"];
  const json wcds = ReadJsonIfPresent(dir / "wcds.json");
  if (wcds.is_object() && wcds.contains("image_ids")) in.wcds_images = wcds["image_ids"].get<std::vector<image_t>>();
  const json clusters = ReadJsonIfPresent(dir / "clusters.json");
  if (clusters.is_object() && clusters.contains("clusters"))
    for (const auto& c : clusters["clusters"]) in.clusters.push_back(c.value("image_ids", std::vector<image_t>{}));
  for (const fs::path& sparse : {dir / "sparse", dir / "sparse" / "0", dir}) {
    if (fs::exists(sparse / "images.bin") || fs::exists(sparse / "images.txt")) {
      in.model = ReadColmapModel(sparse.string());
      break;
    }
  }
  return in;
}

std::string RenderReportHtml(const ReportInputs& in) {
  const auto titles = ReportSectionTitles();
  std::ostringstream h;
  h << kReportHtmlPrefix << "<title>" << Escape(in.title)
    << "</title>\n<style>body{font-family:sans-serif;margin:24px;max-width:1600px;color:#222}"
       "h1{font-size:22px}h2{font-size:18px;border-bottom:1px solid #ccc;padding-bottom:4px}"
       "table{border-collapse:collapse}th,td{border:1px solid #ccc;padding:3px 10px;text-align:left}"
       "th{background:#f2f2f2}svg{margin:6px;border:1px solid #e4e4e4;vertical-align:top}"
       ".missing{color:#999}.flagged{color:#b00}.legend span{display:inline-block;margin-right:14px}</style></head><body>\n";
  h << "<h1>" << Escape(in.title) << "</h1>\n";
  h << Section(titles[0], SummaryTable(in));
  h << Section(titles[1], StageCharts(in.run));
  const std::string g0 = DrawMatchGraph(in, 0);
  h << Section(titles[2], g0.empty() ? "" :
                   g0 + "<p class=\"legend\"><span style=\"color:#d62728\">&#9679; WCDS image</span>"
                        "<span style=\"color:#6baed6\">&#9679; other image</span> edge opacity: Eq. 2 weight</p>");
  const std::string clusters = DrawMatchGraph(in, 1);
  h << Section(titles[3], clusters.empty() ? "" : clusters + MergeTable(in.run));
  h << Section(titles[4], DrawTopView(in.model));
  h << Section(titles[5], FailedImages(in));
  h << Section(titles[6], ErrorCharts(in.model));
  const std::string cp = FlaggedControlPoints(in.run) + CheckPointCharts(in.run);
  h << Section(titles[7], cp.empty() ? "<p>No GCPs were used in this run.</p>" : cp);
  h << Section(titles[8], IntrinsicsTable(in.run));
  h << "</body></html>\n";
  return h.str();
}

bool IsReportHtml(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(4096, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  if (head.rfind(kReportHtmlPrefix, 0) == 0) return true;
  // Reports of older versions: no generator tag, the same head and the first section title.
  const std::string old_prefix = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>";
  return head.rfind(old_prefix, 0) == 0 && head.find(ReportSectionTitles()[0]) != std::string::npos;
}

std::string WriteReportHtml(const std::string& output_dir, const ReportInputs& inputs) {
  const fs::path path = fs::path(output_dir) / "report.html";
  const fs::path tmp = fs::path(output_dir) / ".report.html.tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw InputError(tmp.string() + ": cannot write");
    out << RenderReportHtml(inputs);
    if (!out) throw InputError(tmp.string() + ": write failed");
  }
  fs::rename(tmp, path);
  return path.string();
}

}  // namespace psfm::report
