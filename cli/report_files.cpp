// Writers of the run output files. The HTML page is self-contained: data inline, drawn by a
// small script on canvases (no external assets).
#include "report_files.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "commands.h"
#include "faep/proto/report_json.h"

namespace faep::cli {
namespace {

std::ofstream openOut(const std::string& path) {
  std::ofstream out(path);
  if (!out) throw CommandError("cannot write '" + path + "'");
  out << std::setprecision(6) << std::fixed;
  return out;
}

}  // namespace

std::string topDownGrid(const map::OccupancyMap& map, int* nx, int* ny) {
  const Box3& box = map.explorationBox();
  const Vec3i lo = map.worldToIndex(box.min_m + Vec3::Constant(1e-6));
  const Vec3i hi = map.worldToIndex(box.max_m - Vec3::Constant(1e-6));
  *nx = hi.x() - lo.x() + 1;
  *ny = hi.y() - lo.y() + 1;
  std::string cells;
  cells.reserve(static_cast<size_t>(*nx) * *ny);
  for (int y = hi.y(); y >= lo.y(); --y) {
    for (int x = lo.x(); x <= hi.x(); ++x) {
      char c = '0';
      for (int z = lo.z(); z <= hi.z(); ++z) {
        const auto occ = map.occupancy(Vec3i(x, y, z));
        if (occ == map::Occupancy::kOccupied) {
          c = '2';
          break;
        }
        if (occ == map::Occupancy::kFree) c = '1';
      }
      cells.push_back(c);
    }
  }
  return cells;
}

void writeRunFiles(const std::string& dir, const sim::RunReport& report, const map::OccupancyMap& map,
                   const std::string& config_json) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw CommandError("cannot create output folder '" + dir + "': " + ec.message());

  nlohmann::json report_json = proto::reportToJson(report);
  {
    auto out = openOut(dir + "/report.json");
    out << report_json.dump(2) << "\n";
  }
  {
    auto out = openOut(dir + "/progress.csv");
    out << "t_s,explored_volume_m3,coverage_ratio,frontiers\n";
    for (const auto& p : report.progress)
      out << p.t_s << "," << p.explored_volume_m3 << "," << p.coverage_ratio << "," << p.frontiers << "\n";
  }
  {
    auto out = openOut(dir + "/trajectory.csv");
    out << "t_s,x,y,z,yaw,vx,vy,vz\n";
    for (const auto& s : report.flown)
      out << s.t_s << "," << s.p_W.x() << "," << s.p_W.y() << "," << s.p_W.z() << "," << s.yaw_rad << ","
          << s.v_W.x() << "," << s.v_W.y() << "," << s.v_W.z() << "\n";
  }
  std::string why;
  if (!map.writeBt(dir + "/map.bt", &why)) throw CommandError("cannot write map: " + why);

  // report.html
  int nx = 0, ny = 0;
  const std::string grid = topDownGrid(map, &nx, &ny);
  nlohmann::json path = nlohmann::json::array();
  const size_t stride = std::max<size_t>(1, report.flown.size() / 4000);
  for (size_t i = 0; i < report.flown.size(); i += stride) {
    const auto& s = report.flown[i];
    path.push_back({std::round(s.p_W.x() * 100) / 100, std::round(s.p_W.y() * 100) / 100, std::round(s.t_s * 10) / 10});
  }
  nlohmann::json progress = nlohmann::json::array();
  for (const auto& p : report.progress) progress.push_back({p.t_s, p.explored_volume_m3, p.coverage_ratio});
  nlohmann::json data = {{"report", report_json},
                         {"grid", {{"nx", nx}, {"ny", ny}, {"res", map.resolution()}, {"cells", grid}}},
                         {"box", {{"min", {map.explorationBox().min_m.x(), map.explorationBox().min_m.y()}},
                                  {"max", {map.explorationBox().max_m.x(), map.explorationBox().max_m.y()}}}},
                         {"path", path},
                         {"progress", progress}};
  auto out = openOut(dir + "/report.html");
  out << R"HTML(<!doctype html>
<html><head><meta charset="utf-8"><title>faep exploration report</title>
<style>body{font-family:sans-serif;margin:1.5em;color:#222}table{border-collapse:collapse}
td,th{padding:2px 10px;border-bottom:1px solid #ddd;text-align:left}canvas{border:1px solid #ccc;margin:6px 0}
.row{display:flex;gap:2em;flex-wrap:wrap}</style></head><body>
<h1>Exploration report</h1><div class="row"><div><h2>Metrics</h2><table id="metrics"></table>
<h2>Stage timings (ms)</h2><table id="stages"></table></div>
<div><h2>Map (top-down) and flown path, coloured by time</h2><canvas id="map"></canvas>
<h2>Explored volume over time</h2><canvas id="vol" width="640" height="260"></canvas></div></div>
<details><summary>Configuration</summary><pre id="config"></pre></details>
<script>
const D = )HTML"
      << data.dump() << ";\nconst CONFIG = " << config_json << ";\n"
      << R"HTML(
const R = D.report;
const keys = ['scene','planner','seed','termination','exploration_time_s','flight_distance_m','explored_volume_m3',
  'coverage_ratio','collisions','replans','stops','max_speed_mps','max_acc_mps2','max_yaw_rate_radps','wall_time_s','realtime_factor'];
const fmt = v => typeof v === 'number' ? (Number.isInteger(v) ? v : v.toFixed(3)) : v;
document.getElementById('metrics').innerHTML = keys.map(k => `<tr><th>${k}</th><td>${fmt(R[k])}</td></tr>`).join('');
document.getElementById('stages').innerHTML = '<tr><th>stage</th><th>mean</th><th>p95</th><th>max</th><th>count</th></tr>' +
  Object.entries(R.stage_ms).map(([k, s]) => `<tr><td>${k}</td><td>${s.mean.toFixed(2)}</td><td>${s.p95.toFixed(2)}</td><td>${s.max.toFixed(2)}</td><td>${s.count}</td></tr>`).join('');
document.getElementById('config').textContent = JSON.stringify(CONFIG, null, 2);
(function drawMap() {
  const g = D.grid, scale = Math.max(1, Math.floor(900 / g.nx));
  const c = document.getElementById('map'); c.width = g.nx * scale; c.height = g.ny * scale;
  const ctx = c.getContext('2d'); const img = ctx.createImageData(g.nx, g.ny);
  const col = {'0': [235, 235, 235], '1': [255, 255, 255], '2': [60, 60, 60]};
  for (let i = 0; i < g.cells.length; ++i) { const k = col[g.cells[i]]; img.data.set([k[0], k[1], k[2], 255], 4 * i); }
  const off = document.createElement('canvas'); off.width = g.nx; off.height = g.ny; off.getContext('2d').putImageData(img, 0, 0);
  ctx.imageSmoothingEnabled = false; ctx.drawImage(off, 0, 0, c.width, c.height);
  const x0 = D.box.min[0], y1 = D.box.max[1], s = scale / g.res, T = D.path.length ? D.path[D.path.length - 1][2] : 1;
  ctx.lineWidth = 2;
  for (let i = 1; i < D.path.length; ++i) {
    const a = D.path[i - 1], b = D.path[i], h = 240 - 240 * (b[2] / Math.max(T, 1e-6));
    ctx.strokeStyle = `hsl(${h},90%,45%)`; ctx.beginPath();
    ctx.moveTo((a[0] - x0) * s, (y1 - a[1]) * s); ctx.lineTo((b[0] - x0) * s, (y1 - b[1]) * s); ctx.stroke();
  }
})();
(function drawVolume() {
  const c = document.getElementById('vol'), ctx = c.getContext('2d'), P = D.progress;
  if (!P.length) return;
  const W = c.width - 60, H = c.height - 40, tmax = P[P.length - 1][0] || 1, vmax = Math.max(...P.map(p => p[1]), 1);
  ctx.strokeStyle = '#888'; ctx.strokeRect(50, 10, W, H); ctx.fillStyle = '#222'; ctx.font = '12px sans-serif';
  ctx.fillText('0', 40, H + 14); ctx.fillText(vmax.toFixed(0) + ' m3', 2, 20); ctx.fillText(tmax.toFixed(0) + ' s', 50 + W - 30, H + 28);
  ctx.strokeStyle = '#c0392b'; ctx.lineWidth = 2; ctx.beginPath();
  P.forEach((p, i) => { const x = 50 + W * p[0] / tmax, y = 10 + H - H * p[1] / vmax; i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
  ctx.stroke();
})();
</script></body></html>
)HTML";
}

}  // namespace faep::cli
