// Writers of the run output files (report.html: report_view.cpp).
#include "report_files.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "commands.h"
#include "faep/proto/report_json.h"
#include "faep/proto/config_json.h"
#include "faep/sim/time_split.h"
#include "report_view.h"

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

nlohmann::json timeSplitJson(const sim::RunReport& report) {
  const sim::TimeSplit t = sim::splitTime(report);
  return {{"new_space_s", t.new_space_s},
          {"explored_space_s", t.explored_space_s},
          {"turning_s", t.turning_s},
          {"stopped_s", t.stopped_s}};
}

void writeRunFiles(const std::string& dir, const sim::RunReport& report, const map::OccupancyMap& map,
                   const std::string& config_json, const ReportExtras* extras,
                   const nlohmann::json& extra) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw CommandError("cannot create output folder '" + dir + "': " + ec.message());

  nlohmann::json report_json = proto::reportToJson(report);
  report_json["time_split"] = timeSplitJson(report);
  for (const auto& [k, v] : extra.items()) report_json[k] = v;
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

  auto out = openOut(dir + "/report.html");
  writeReportHtml(out, report, report_json, map, config_json, extras);
}

}  // namespace faep::cli
