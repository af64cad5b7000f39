// Floor plan, final planner state and 3D snapshot of a run for report.html.
#include "report_view.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "faep/service/planning_session.h"
#include "faep/viewer/viewer_hub.h"
#include "faep/viewer/viewer_model.h"
#include "faep/viewer/web_assets.h"

namespace faep::cli {

FloorPlan floorPlan(const map::OccupancyMap& map) {
  FloorPlan fp;
  const Box3& box = map.explorationBox();
  const Vec3i lo = map.worldToIndex(box.min_m + Vec3::Constant(1e-6));
  const Vec3i hi = map.worldToIndex(box.max_m - Vec3::Constant(1e-6));
  fp.nx = hi.x() - lo.x() + 1;
  fp.ny = hi.y() - lo.y() + 1;
  fp.res = map.resolution();
  // Occupied columns per layer; slabs are the layers that cover most of the box.
  std::vector<int> per_layer(hi.z() - lo.z() + 1, 0);
  for (int x = lo.x(); x <= hi.x(); ++x)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int z = lo.z(); z <= hi.z(); ++z)
        if (map.occupancy(Vec3i(x, y, z)) == map::Occupancy::kOccupied) ++per_layer[z - lo.z()];
  const double columns = static_cast<double>(fp.nx) * fp.ny;
  const int mid = static_cast<int>(per_layer.size()) / 2;
  int z0 = 0, z1 = static_cast<int>(per_layer.size());  // drawn layers [z0, z1) relative to lo.z()
  for (int k = 0; k < mid; ++k)
    if (per_layer[k] > 0.3 * columns) z0 = k + 1;
  for (int k = static_cast<int>(per_layer.size()) - 1; k >= mid; --k)
    if (per_layer[k] > 0.3 * columns) z1 = k;
  fp.z_lo_m = map.indexToWorld(Vec3i(0, 0, lo.z() + z0)).z() - fp.res / 2;
  fp.z_hi_m = map.indexToWorld(Vec3i(0, 0, lo.z() + z1)).z() - fp.res / 2;
  fp.cells.reserve(static_cast<size_t>(columns));
  int obstacles = 0;
  for (int y = hi.y(); y >= lo.y(); --y)
    for (int x = lo.x(); x <= hi.x(); ++x) {
      char c = '0';
      for (int z = lo.z() + z1 - 1; z >= lo.z() + z0; --z) {
        const auto occ = map.occupancy(Vec3i(x, y, z));
        if (occ == map::Occupancy::kOccupied) {
          c = static_cast<char>('2' + std::min(z - lo.z() - z0, 70));
          ++obstacles;
          break;
        }
        if (occ == map::Occupancy::kFree) c = '1';
      }
      fp.cells.push_back(c);
    }
  fp.obstacle_fraction = columns > 0 ? obstacles / columns : 0.0;
  return fp;
}

ReportExtras reportExtras(const sim::Explorer& explorer, const sim::RunReport& report, const std::string& planner_label,
                          const std::string& scene_name, std::vector<std::pair<double, StageTimes>> plan_stage_ms) {
  ReportExtras x;
  x.plan_stage_ms = std::move(plan_stage_ms);
  const service::PlanningSession& session = explorer.session();
  const planner::ExplorationPlanner& planner = session.planner();
  for (const frontier::Frontier& f : planner.frontiers().frontiers()) {
    std::vector<double> xy;
    for (const Vec3& p : f.filtered_W) {
      xy.push_back(p.x());
      xy.push_back(p.y());
    }
    x.frontier_xy.push_back(std::move(xy));
    if (!f.viewpoints.empty()) {
      const frontier::Viewpoint& v = f.viewpoints.front();
      x.viewpoints.push_back({v.p_W.x(), v.p_W.y(), v.p_W.z(), v.yaw_rad});
    }
  }
  // The 3D view: one model update of the final state, with the whole flown path.
  viewer::SessionInfo info;
  info.session_id = "report";
  info.scene = scene_name;
  info.planner = planner_label;
  info.limits = session.config().planner.limits;
  info.fov = sensing::FovModel::FromCamera(session.config().camera, session.config().sensing.max_range_m);
  viewer::ViewerModel model(session.map(), info);
  viewer::LiveNumbers live;
  live.t_s = report.exploration_time_s;
  live.state = session.state();
  live.explored_m3 = report.explored_volume_m3;
  live.coverage = report.coverage_ratio;
  live.replans = report.replans;
  live.frames = report.frames_integrated;
  live.termination = report.termination;
  viewer::ViewerUpdate u = model.update(session.map(), Box3::Empty(), planner, session.trajectory(), live);
  u.flown.clear();
  const size_t stride = std::max<size_t>(1, report.flown.size() / 3000);
  for (size_t i = 0; i < report.flown.size(); i += stride) {
    const sim::FlownSample& s = report.flown[i];
    u.flown.push_back({static_cast<float>(s.t_s), static_cast<float>(s.p_W.x()), static_cast<float>(s.p_W.y()),
                       static_cast<float>(s.p_W.z())});
  }
  viewer::ViewerHub hub(model.helloJson(), session.map().voxelCount());
  hub.push(u);
  for (const viewer::OutMessage& m : hub.snapshot()) x.view_messages.emplace_back(m.binary, *m.data);
  return x;
}

}  // namespace faep::cli

namespace faep::cli {
namespace {

std::string base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (size_t i = 0; i < in.size(); i += 3) {
    uint32_t v = static_cast<uint8_t>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<uint8_t>(in[i + 1]) << 8;
    if (i + 2 < in.size()) v |= static_cast<uint8_t>(in[i + 2]);
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < in.size() ? k[(v >> 6) & 63] : '=';
    out += i + 2 < in.size() ? k[v & 63] : '=';
  }
  return out;
}

bool readFile(const std::string& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream s;
  s << in.rdbuf();
  *out = s.str();
  return true;
}

// Inline scripts must not close their <script> element.
std::string scriptSafe(std::string s) {
  for (size_t p = 0; (p = s.find("</script", p)) != std::string::npos; p += 2) s.replace(p, 2, "<\\/");
  return s;
}

double round2(double v) { return std::round(v * 100) / 100; }

}  // namespace

void writeReportHtml(std::ostream& out, const sim::RunReport& report, const nlohmann::json& report_json,
                     const map::OccupancyMap& map, const std::string& config_json, const ReportExtras* extras) {
  using nlohmann::json;
  const FloorPlan fp = floorPlan(map);
  json path = json::array(), motion = json::array();
  const size_t stride = std::max<size_t>(1, report.flown.size() / 3000);
  // Per thinned sample: speed, and the largest acceleration and |yaw rate| of its window (frame to frame).
  for (size_t i = 0; i < report.flown.size(); i += stride) {
    const sim::FlownSample& s = report.flown[i];
    path.push_back({round2(s.p_W.x()), round2(s.p_W.y()), std::round(s.t_s * 10) / 10});
    double acc = 0, yaw_rate = 0;
    for (size_t j = std::max<size_t>(i, 1); j < std::min(report.flown.size(), i + stride); ++j) {
      const sim::FlownSample& a = report.flown[j - 1];
      const sim::FlownSample& b = report.flown[j];
      const double dt = b.t_s - a.t_s;
      if (dt <= 0) continue;
      acc = std::max(acc, (b.v_W - a.v_W).norm() / dt);
      const double yr = wrapAngle(b.yaw_rad - a.yaw_rad) / dt;
      if (std::abs(yr) > std::abs(yaw_rate)) yaw_rate = yr;
    }
    motion.push_back({std::round(s.t_s * 100) / 100, round2(s.v_W.norm()), round2(acc), round2(yaw_rate)});
  }
  json progress = json::array();
  for (const auto& p : report.progress) progress.push_back({p.t_s, p.explored_volume_m3, p.coverage_ratio});
  json limits = json::object();
  try {
    limits = json::parse(config_json).at("limits");
  } catch (const std::exception&) {
  }
  json stages = json::array(), frontiers = json::array(), viewpoints = json::array();
  if (extras != nullptr) {
    for (const auto& [t, st] : extras->plan_stage_ms) {
      json o = json::object();
      for (const char* k : {"total", "global", "esdf", "trajectory", "heading"})
        if (st.count(k)) o[k] = std::round(st.at(k) * 100) / 100;
      stages.push_back({std::round(t * 100) / 100, o});
    }
    for (const auto& f : extras->frontier_xy) {
      json xy = json::array();
      for (const double v : f) xy.push_back(round2(v));
      frontiers.push_back(xy);
    }
    for (const auto& v : extras->viewpoints) viewpoints.push_back({round2(v[0]), round2(v[1]), round2(v[2]), round2(v[3])});
  }
  const Box3& box = map.explorationBox();
  const json data = {{"report", report_json},
                     {"plan", {{"nx", fp.nx}, {"ny", fp.ny}, {"res", fp.res}, {"z_lo", fp.z_lo_m}, {"z_hi", fp.z_hi_m},
                               {"cells", fp.cells}, {"obstacle_fraction", fp.obstacle_fraction}}},
                     {"box", {{"min", {box.min_m.x(), box.min_m.y()}}, {"max", {box.max_m.x(), box.max_m.y()}}}},
                     {"path", path}, {"motion", motion}, {"progress", progress}, {"limits", limits},
                     {"stages", stages}, {"frontiers", frontiers}, {"viewpoints", viewpoints}};
  std::string report_js, report_css, viewer_js, viewer_css, three, orbit;
  viewer::webAsset("report.js", &report_js);
  viewer::webAsset("report.css", &report_css);
  viewer::webAsset("viewer.js", &viewer_js);
  viewer::webAsset("viewer.css", &viewer_css);
  const std::string three_dir = "/usr/share/javascript/three";
  const bool has_three = extras != nullptr && !extras->view_messages.empty() &&
                         readFile(three_dir + "/three.min.js", &three) &&
                         readFile(three_dir + "/examples/js/controls/OrbitControls.js", &orbit);
  out << "<!doctype html>\n<!-- faep exploration report: self-contained (data and scripts inline). -->\n"
      << "<html lang=\"en\"><head><meta charset=\"utf-8\"><title>faep report: " << report.scene << " / " << report.planner
      << "</title><link rel=\"icon\" href=\"data:,\">\n<style>" << viewer_css << report_css << "</style></head>\n"
      << "<body class=\"report\" data-mode=\"report\">\n<h1>Exploration report: " << report.scene << " · " << report.planner
      << " · seed " << report.seed << "</h1>\n<div id=\"report-status\"></div>\n"
      << "<div class=\"row\"><div><h2>Metrics</h2><table id=\"metrics\"></table><p class=\"note\" id=\"notes\"></p>"
      << "<h2>Stage timings (ms)</h2><table id=\"stages\"></table></div>\n"
      << "<div><h2>Floor plan, flown path by time, final frontiers and viewpoints</h2><canvas id=\"map\"></canvas>"
      << "<div>obstacle height:<span id=\"height-legend\"></span><span class=\"sw\" style=\"background:#fff\"></span>free"
      << "<span class=\"sw\" style=\"background:#e1e1e1\"></span>unknown<span class=\"sw\" style=\"background:#00a000;"
      << "border-radius:6px\"></span>start<span class=\"sw\" style=\"background:#d00000\"></span>end"
      << "<span class=\"sw\" style=\"background:#1060ff\"></span>viewpoint (yaw)<span class=\"sw\" "
      << "style=\"background:#1f77b4\"></span>frontier cells</div><p class=\"caption\" id=\"map-caption\"></p></div></div>\n";
  if (has_three)
    out << "<h2>3D view (final state; drag to rotate, wheel to zoom)</h2>\n<div id=\"faep-viewer\" class=\"faep-viewer\">"
           "<div class=\"view\"></div><aside class=\"panel\"></aside></div>\n";
  else
    out << "<p>No 3D view: " << (extras == nullptr ? "the run recorded no final planner state" : "three.js (libjs-three) is not installed")
        << ".</p>\n";
  out << "<h2>Speed, acceleration and yaw rate</h2><canvas id=\"speed\" width=\"900\" height=\"170\"></canvas>"
      << "<canvas id=\"acc\" width=\"900\" height=\"170\"></canvas><canvas id=\"yawrate\" width=\"900\" height=\"170\"></canvas>\n"
      << "<h2>Planning time per plan</h2><canvas id=\"stage-plot\" width=\"900\" height=\"220\"></canvas>\n"
      << "<h2>Explored volume and coverage</h2><canvas id=\"progress\" width=\"900\" height=\"220\"></canvas>\n"
      << "<details><summary>Configuration</summary><pre id=\"config\"></pre></details>\n"
      << "<script>window.FAEP_REPORT = " << scriptSafe(data.dump()) << ";\ndocument.getElementById('config').textContent = "
      << "JSON.stringify(" << scriptSafe(config_json) << ", null, 2);</script>\n"
      << "<script>" << scriptSafe(report_js) << "</script>\n";
  if (has_three) {
    json snapshot = json::array();
    for (const auto& [binary, msg] : extras->view_messages)
      snapshot.push_back(binary ? json{{"bin", base64(msg)}} : json{{"text", msg}});
    out << "<script>" << scriptSafe(three) << "</script>\n<script>" << scriptSafe(orbit) << "</script>\n"
        << "<script>window.FAEP_SNAPSHOT = " << scriptSafe(snapshot.dump()) << ";</script>\n<script>"
        << scriptSafe(viewer_js) << "</script>\n";
  }
  out << "</body></html>\n";
}

}  // namespace faep::cli
