// `faep bench`: every scene x planner x seed exploration (in parallel, in process), each run's
// files as `faep explore` writes them, and the FAEP paper's Table I (table.md, table.csv),
// summary.json and one self-contained page (index.html: volume over time, flown paths, stage
// timings).
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "commands.h"
#include "faep/common/statistics.h"
#include "faep/proto/config_json.h"
#include "faep/proto/report_json.h"
#include "faep/viewer/web_assets.h"
#include "oracle_run.h"
#include "option_checks.h"
#include "report_files.h"
#include "run_setup.h"

namespace faep::cli {
namespace {

// Replaces the first `what` in *s (the page templates' placeholders).
void replaceOnce(std::string* s, const std::string& what, const std::string& with) {
  const size_t at = s->find(what);
  if (at == std::string::npos) throw CommandError("bench page template lacks '" + what + "'", kExitFailure);
  s->replace(at, what.size(), with);
}

namespace fs = std::filesystem;
using nlohmann::json;

struct BenchArgs {
  std::string scenes = "office,outdoor";
  std::string planners = "faep,fuel,aeplanner,nbvp";
  int seeds = 3;
  int jobs = 1;
  std::string out = "out/bench";
  double time_limit_s = 1200.0;
  std::string compute_time = "measured";
  std::string config;
  bool resume = false;
};

std::vector<std::string> splitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

bool looksLikePath(const std::string& s) {
  return s.find('/') != std::string::npos || s.find('.') != std::string::npos;
}

std::string sanitize(std::string s) {
  for (char& c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_')) c = '_';
  return s;
}

struct Job {
  std::string scene_arg;  // as given (name or path)
  std::string planner;    // as given (may be an ablation name)
  int seed = 1;
};

// What the table and the page keep of one run.
struct JobResult {
  bool ok = false;
  bool reused = false;  // read back from DIR/runs/LABEL/bench-run.json (--resume)
  std::string error;
  std::string dir;
  sim::RunReport report;  // flown and progress kept for the page
  nlohmann::json time_split;                          // timeSplitJson of the full flown record
  nlohmann::json oracle = nlohmann::json::object();   // the oracle's report fields (oracle runs)
  std::string grid;       // top-down map
  int nx = 0, ny = 0;
  double res = 0.1;
  Box3 box;
};

std::string fmt(double v, int prec = 1) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(prec) << v;
  return os.str();
}

class ProgressLine {
 public:
  explicit ProgressLine(size_t total) : total_(total), tty_(isatty(fileno(stderr))) {}
  void started(const std::string& label) {
    std::lock_guard<std::mutex> lock(mu_);
    running_.push_back(label);
    if (!tty_) std::fprintf(stderr, "[%zu/%zu] %s: started\n", done_, total_, label.c_str());
    draw();
  }
  void finished(const std::string& label, const JobResult& r) {
    std::lock_guard<std::mutex> lock(mu_);
    ++done_;
    running_.erase(std::remove(running_.begin(), running_.end(), label), running_.end());
    if (tty_) {
      std::fprintf(stderr, "\r\033[K");
    }
    if (r.ok) {
      std::fprintf(stderr, "[%zu/%zu] %s: %s after %.1f s, %.1f m, %.1f m3 (coverage %.3f), %d collisions, wall %.1f s%s\n",
                   done_, total_, label.c_str(), r.report.termination.c_str(), r.report.exploration_time_s,
                   r.report.flight_distance_m, r.report.explored_volume_m3, r.report.coverage_ratio,
                   r.report.collisions, r.report.wall_time_s, r.reused ? " (reused)" : "");
    } else {
      std::fprintf(stderr, "[%zu/%zu] %s: FAILED: %s\n", done_, total_, label.c_str(), r.error.c_str());
    }
    draw();
  }

 private:
  // The bar of the runs in progress, rewritten in place on a terminal; none once all are done, so
  // the last line printed is a finished run's (ended by its newline).
  void draw() {
    if (!tty_ || done_ == total_) return;
    const int width = 30;
    const int filled = total_ ? static_cast<int>(width * done_ / total_) : width;
    std::string running;
    for (const auto& r : running_) running += (running.empty() ? "" : ", ") + r;
    std::fprintf(stderr, "\r\033[K[%s%s] %zu/%zu  running: %s", std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), done_, total_, running.c_str());
    std::fflush(stderr);
  }
  std::mutex mu_;
  size_t total_, done_ = 0;
  bool tty_;
  std::vector<std::string> running_;
};

// The oracle's planner name in --planners: the full-knowledge tour (faep oracle), flown after the
// other runs, to FAEP's median final coverage ratio on the scene.
constexpr const char* kOracle = "oracle";

JobResult runJob(const Job& job, const BenchArgs& args, const sim::RunConfig& base_config, const std::string& dir,
                 double oracle_target) {
  JobResult r;
  r.dir = dir;
  try {
    sim::RunConfig config = base_config;
    sim::RunOptions options;
    const bool oracle = job.planner == kOracle;
    options.planner = oracle ? "faep" : resolvePlannerName(job.planner, &config);
    options.seed = static_cast<uint64_t>(job.seed);
    options.time_limit_s = args.time_limit_s;
    parseComputeTime(args.compute_time, &options);
    config.planner.nbvp.seed = job.seed;
    const sim::Scene scene = loadSceneOrThrow(job.scene_arg, config, options.seed);
    if (oracle) {
      OracleRunResult o = runOracle(scene, config, options, oracle_target, dir);
      r.report = std::move(o.report);
      r.oracle = o.extra;
      r.grid = o.grid;
      r.nx = o.nx;
      r.ny = o.ny;
      r.res = o.res;
      r.box = o.box;
    } else {
      sim::Explorer explorer(scene, config, options);
      std::string why;
      if (!explorer.init(&why)) throw CommandError(why);
      r.report = explorer.run();
      r.report.planner = job.planner;
      writeRunFiles(dir, r.report, explorer.map(), proto::configToJson(config).dump());
      r.grid = topDownGrid(explorer.map(), &r.nx, &r.ny);
      r.res = explorer.map().resolution();
      r.box = explorer.map().explorationBox();
    }
    r.time_split = timeSplitJson(r.report);
    r.ok = true;
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  return r;
}

// --resume: each finished run leaves DIR/runs/LABEL/bench-run.json with what the table and the
// page need (report, progress, thinned path, top-down map) and the key it was run with. A later
// bench with --resume reads a run back instead of flying it again when the key is the same: scene
// argument, planner, seed, time limit, compute-time mode and the whole configuration. It cannot
// see a change of the faep binary itself.
json runKey(const Job& job, const BenchArgs& args, const json& config_json) {
  return {{"scene", job.scene_arg}, {"planner", job.planner}, {"seed", job.seed},
          {"time_limit_s", args.time_limit_s}, {"compute_time", args.compute_time}, {"config", config_json}};
}

void writeRunCache(const JobResult& r, const json& key) {
  json progress = json::array(), flown = json::array();
  for (const auto& p : r.report.progress) progress.push_back({p.t_s, p.explored_volume_m3, p.coverage_ratio, p.frontiers});
  for (const auto& f : r.report.flown) flown.push_back({f.t_s, f.p_W.x(), f.p_W.y(), f.p_W.z()});
  const json doc = {{"format", "faep-bench-run/1"},
                    {"key", key},
                    {"report", proto::reportToJson(r.report)},
                    {"time_split", r.time_split},
                    {"oracle", r.oracle},
                    {"progress", progress},
                    {"flown", flown},
                    {"grid", {{"nx", r.nx}, {"ny", r.ny}, {"res", r.res}, {"cells", r.grid}}},
                    {"box", {{"min", {r.box.min_m.x(), r.box.min_m.y(), r.box.min_m.z()}},
                             {"max", {r.box.max_m.x(), r.box.max_m.y(), r.box.max_m.z()}}}}};
  const std::string path = r.dir + "/bench-run.json", tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw CommandError("cannot write '" + tmp + "'");
    out << doc.dump() << "\n";
    if (!out) throw CommandError("cannot write '" + tmp + "'");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw CommandError("cannot rename '" + tmp + "' to '" + path + "': " + ec.message());
}

// The cached run of dir when its key matches; false (with why) when absent, unreadable or stale.
bool readRunCache(const std::string& dir, const json& key, JobResult* r, std::string* why) {
  const std::string path = dir + "/bench-run.json";
  std::ifstream in(path);
  if (!in) {
    *why = "no " + path;
    return false;
  }
  try {
    const json doc = json::parse(in);
    if (doc.value("format", "") != "faep-bench-run/1") {
      *why = path + ": format is not faep-bench-run/1";
      return false;
    }
    if (doc.at("key") != key) {
      *why = path + ": run with other options or configuration";
      return false;
    }
    r->report = proto::reportFromJson(doc.at("report"));
    r->time_split = doc.at("time_split");
    r->oracle = doc.at("oracle");
    for (const auto& p : doc.at("progress")) {
      sim::ProgressSample s;
      s.t_s = p.at(0).get<double>();
      s.explored_volume_m3 = p.at(1).get<double>();
      s.coverage_ratio = p.at(2).get<double>();
      s.frontiers = p.at(3).get<int>();
      r->report.progress.push_back(s);
    }
    for (const auto& f : doc.at("flown")) {
      sim::FlownSample s;  // the page needs the path only: velocity and yaw are not kept
      s.t_s = f.at(0).get<double>();
      s.p_W = Vec3(f.at(1).get<double>(), f.at(2).get<double>(), f.at(3).get<double>());
      r->report.flown.push_back(s);
    }
    const json& g = doc.at("grid");
    r->nx = g.at("nx").get<int>();
    r->ny = g.at("ny").get<int>();
    r->res = g.at("res").get<double>();
    r->grid = g.at("cells").get<std::string>();
    const json& b = doc.at("box");
    for (int k = 0; k < 3; ++k) {
      r->box.min_m[k] = b.at("min").at(k).get<double>();
      r->box.max_m[k] = b.at("max").at(k).get<double>();
    }
  } catch (const json::exception& e) {
    *why = path + ": " + e.what();
    return false;
  }
  r->dir = dir;
  r->ok = true;
  r->reused = true;
  return true;
}

// Per (scene, method): the runs' values of one measure.
struct Group {
  std::string scene, method;
  std::vector<const JobResult*> runs;
  std::vector<double> values(double sim::RunReport::*field) const {
    std::vector<double> v;
    for (const auto* r : runs) v.push_back(r->report.*field);
    return v;
  }
  std::vector<double> stops() const {
    std::vector<double> v;
    for (const auto* r : runs) v.push_back(r->report.stops);
    return v;
  }
  int collisions() const {
    int c = 0;
    for (const auto* r : runs) c += r->report.collisions;
    return c;
  }
  // The largest hand-over jump per quantity over the group's runs, and their count.
  planner::HandoverMax handoverMax() const {
    planner::HandoverMax m;
    for (const auto* r : runs) m.merge(r->report.handover_max);
    return m;
  }
  double maxOf(double sim::RunReport::*field) const {
    double m = 0.0;
    for (const auto* r : runs) m = std::max(m, r->report.*field);
    return m;
  }
  std::string terminations() const {
    std::map<std::string, int> n;
    for (const auto* r : runs) ++n[r->report.termination];
    std::string s;
    for (const auto& [k, c] : n) s += (s.empty() ? "" : " ") + k + ":" + std::to_string(c);
    return s;
  }
};

// Per scene: the oracle's average flown time (scenes without an oracle run are absent).
std::map<std::string, double> oracleTimes(const std::vector<Group>& groups) {
  std::map<std::string, double> t;
  for (const Group& g : groups)
    if (g.method == kOracle) t[g.scene] = summarize(g.values(&sim::RunReport::exploration_time_s)).mean;
  return t;
}

// oracle_ratio: the group's average exploration time over the oracle's on its scene; NaN without one.
double oracleRatio(const Group& g, const std::map<std::string, double>& oracle_s) {
  const auto it = oracle_s.find(g.scene);
  if (it == oracle_s.end() || !(it->second > 0)) return std::nan("");
  return summarize(g.values(&sim::RunReport::exploration_time_s)).mean / it->second;
}

// The oracle runs' values of one report field (viewpoint_count, tour_lower_bound_s, ...).
std::vector<double> oracleValues(const Group& g, const char* key) {
  std::vector<double> v;
  for (const auto* r : g.runs)
    if (r->oracle.contains(key)) v.push_back(r->oracle[key].get<double>());
  return v;
}

json statsJson(const SummaryStats& s) {
  return {{"avg", s.mean}, {"std", s.std_dev}, {"max", s.max}, {"min", s.min}, {"n", s.count}};
}

void writeTables(const std::string& out, const std::vector<Group>& groups, const BenchArgs& args,
                 const std::vector<std::string>& skipped, const std::vector<const JobResult*>& failed) {
  std::ofstream md(out + "/table.md");
  if (!md) throw CommandError("cannot write '" + out + "/table.md'");
  md << "# Exploration statistics (FAEP paper, Table I layout)\n\n"
     << "Seeds per cell: " << args.seeds << "; compute time: " << args.compute_time << "; time limit: "
     << fmt(args.time_limit_s, 0) << " s. Std is the sample standard deviation (n − 1 denominator; 0 for one run). "
     << "Coverage (m³) = explored_volume_m3; coverage ratio = known fraction of the observable voxels; stops = "
     << "times the vehicle stood still (< 0.1 m/s) for more than 0.5 s (mean per run); collisions = total.\n\n";
  md << "| Scene | Method | Time Avg | Time Std | Time Max | Time Min | Dist Avg | Dist Std | Dist Max | Dist Min | "
        "Cov m³ Avg | Cov m³ Std | Cov m³ Max | Cov m³ Min | Cov ratio Avg | Stops Avg | Collisions | Terminations | "
        "Oracle ratio |\n";
  md << "|---|---|";
  for (int i = 0; i < 17; ++i) md << "---:|";
  md << "\n";
  std::ofstream csv(out + "/table.csv");
  if (!csv) throw CommandError("cannot write '" + out + "/table.csv'");
  csv << "scene,method,runs,time_avg_s,time_std_s,time_max_s,time_min_s,distance_avg_m,distance_std_m,distance_max_m,"
         "distance_min_m,coverage_avg_m3,coverage_std_m3,coverage_max_m3,coverage_min_m3,coverage_ratio_avg,"
         "coverage_ratio_std,stops_avg,collisions_total,terminations,oracle_ratio,handover_dp_max_m,handover_dv_max_mps,"
         "handover_da_max_mps2,handover_dyaw_max_rad,handover_dyaw_rate_max_radps,handovers,max_speed_mps,"
         "max_acc_mps2,max_yaw_rate_radps\n";
  const std::map<std::string, double> oracle_s = oracleTimes(groups);
  auto ratioText = [&](const Group& g, int prec) {
    const double r = oracleRatio(g, oracle_s);
    return std::isnan(r) ? std::string() : fmt(r, prec);
  };
  std::string last_scene;
  for (const Group& g : groups) {
    const SummaryStats t = summarize(g.values(&sim::RunReport::exploration_time_s));
    const SummaryStats d = summarize(g.values(&sim::RunReport::flight_distance_m));
    const SummaryStats c = summarize(g.values(&sim::RunReport::explored_volume_m3));
    const SummaryStats cr = summarize(g.values(&sim::RunReport::coverage_ratio));
    const SummaryStats st = summarize(g.stops());
    md << "| " << (g.scene == last_scene ? "" : g.scene) << " | " << g.method;
    for (const SummaryStats* s : {&t, &d, &c})
      md << " | " << fmt(s->mean) << " | " << fmt(s->std_dev) << " | " << fmt(s->max) << " | " << fmt(s->min);
    md << " | " << fmt(cr.mean, 3) << " | " << fmt(st.mean) << " | " << g.collisions() << " | " << g.terminations()
       << " | " << ratioText(g, 2) << " |\n";
    csv << g.scene << "," << g.method << "," << g.runs.size();
    for (const SummaryStats* s : {&t, &d, &c})
      csv << "," << fmt(s->mean, 3) << "," << fmt(s->std_dev, 3) << "," << fmt(s->max, 3) << "," << fmt(s->min, 3);
    csv << "," << fmt(cr.mean, 4) << "," << fmt(cr.std_dev, 4) << "," << fmt(st.mean, 2) << "," << g.collisions()
        << "," << g.terminations() << "," << ratioText(g, 4);
    const planner::HandoverMax h = g.handoverMax();
    csv << "," << fmt(h.max.dp_m, 4) << "," << fmt(h.max.dv_mps, 4) << "," << fmt(h.max.da_mps2, 3) << ","
        << fmt(h.max.dyaw_rad, 4) << "," << fmt(h.max.dyaw_rate_radps, 4) << "," << h.count << ","
        << fmt(g.maxOf(&sim::RunReport::max_speed_mps), 3) << "," << fmt(g.maxOf(&sim::RunReport::max_acc_mps2), 3)
        << "," << fmt(g.maxOf(&sim::RunReport::max_yaw_rate_radps), 3) << "\n";
    last_scene = g.scene;
  }
  if (!oracle_s.empty()) {
    // The oracle per scene: flown time, the tour's lower bound, viewpoints, and each method's ratio.
    md << "\nOracle (full-knowledge tour, `faep oracle`): averages over the seeds; ratio = method time / oracle time.\n\n"
       << "| Scene | Oracle time (s) | Tour lower bound (s) | Viewpoints | Oracle cov ratio | Target cov ratio | Ratios |\n"
       << "|---|---:|---:|---:|---:|---:|---|\n";
    for (const Group& o : groups) {
      if (o.method != kOracle) continue;
      std::string ratios;
      for (const Group& g : groups)
        if (g.scene == o.scene && g.method != kOracle) ratios += (ratios.empty() ? "" : ", ") + g.method + " " + ratioText(g, 2);
      md << "| " << o.scene << " | " << fmt(oracle_s.at(o.scene)) << " | "
         << fmt(summarize(oracleValues(o, "tour_lower_bound_s")).mean) << " | "
         << fmt(summarize(oracleValues(o, "viewpoint_count")).mean) << " | "
         << fmt(summarize(o.values(&sim::RunReport::coverage_ratio)).mean, 3) << " | "
         << fmt(summarize(oracleValues(o, "target_coverage")).mean, 3) << " | " << ratios << " |\n";
    }
  }
  md << "\n## Hand-overs and flown limits\n\nLargest jump between the trajectory flown and the one taking over, at "
        "its activation, over all runs (bounds: 0.01 m, 0.05 m/s, 0.5 m/s², 0.02 rad, 0.05 rad/s), and the largest "
        "flown speed, acceleration and yaw rate.\n\n"
     << "| Scene | Method | Hand-overs | dp m | dv m/s | da m/s² | dyaw rad | dyaw rate rad/s | Speed max | Acc max | "
        "Yaw rate max |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const Group& g : groups) {
    const planner::HandoverMax h = g.handoverMax();
    md << "| " << g.scene << " | " << g.method << " | " << h.count << " | " << fmt(h.max.dp_m, 4) << " | "
       << fmt(h.max.dv_mps, 4) << " | " << fmt(h.max.da_mps2, 3) << " | " << fmt(h.max.dyaw_rad, 4) << " | "
       << fmt(h.max.dyaw_rate_radps, 4) << " | " << fmt(g.maxOf(&sim::RunReport::max_speed_mps), 3) << " | "
       << fmt(g.maxOf(&sim::RunReport::max_acc_mps2), 3) << " | " << fmt(g.maxOf(&sim::RunReport::max_yaw_rate_radps), 3)
       << " |\n";
  }
  if (!skipped.empty()) {
    md << "\nSkipped scenes:\n";
    for (const auto& s : skipped) md << "- " << s << "\n";
  }
  if (!failed.empty()) {
    md << "\nFailed runs (not in the table):\n";
    for (const auto* r : failed) md << "- " << r->dir << ": " << r->error << "\n";
  }
}

json aggregateStages(const Group& g) {
  // Count-weighted mean of the per-run means; p95 and max are the largest per-run values.
  std::map<std::string, StageStats> acc;
  for (const auto* r : g.runs) {
    for (const auto& [name, s] : r->report.stage_ms) {
      StageStats& a = acc[name];
      const int n = a.count + s.count;
      if (n > 0) a.mean_ms = (a.mean_ms * a.count + s.mean_ms * s.count) / n;
      a.count = n;
      a.p95_ms = std::max(a.p95_ms, s.p95_ms);
      a.max_ms = std::max(a.max_ms, s.max_ms);
    }
  }
  json j = json::object();
  for (const auto& [name, s] : acc) j[name] = {{"mean", s.mean_ms}, {"p95", s.p95_ms}, {"max", s.max_ms}, {"count", s.count}};
  return j;
}

void writeSummaryAndPage(const std::string& out, const std::vector<Group>& groups, const BenchArgs& args,
                         const std::vector<std::string>& skipped, const std::vector<const JobResult*>& failed,
                         const sim::RunConfig& config) {
  json summary;
  summary["args"] = {{"scenes", args.scenes}, {"planners", args.planners}, {"seeds", args.seeds},
                     {"jobs", args.jobs}, {"time_limit_s", args.time_limit_s}, {"compute_time", args.compute_time}};
  summary["std_definition"] = "sample standard deviation (n - 1 denominator; 0 for one run)";
  summary["config"] = proto::configToJson(config);
  summary["skipped_scenes"] = skipped;
  json failed_j = json::array();
  for (const auto* r : failed) failed_j.push_back({{"dir", r->dir}, {"error", r->error}});
  summary["failed_runs"] = failed_j;
  json groups_j = json::array();
  json page_scenes = json::object();
  const std::map<std::string, double> oracle_s = oracleTimes(groups);
  for (const Group& g : groups) {
    json runs = json::array();
    for (const auto* r : g.runs) {
      json rj = proto::reportToJson(r->report);
      rj["dir"] = r->dir;
      rj["time_split"] = r->time_split;
      for (const auto& [k, v] : r->oracle.items()) rj[k] = v;
      runs.push_back(rj);
    }
    groups_j.push_back({{"scene", g.scene},
                        {"method", g.method},
                        {"exploration_time_s", statsJson(summarize(g.values(&sim::RunReport::exploration_time_s)))},
                        {"flight_distance_m", statsJson(summarize(g.values(&sim::RunReport::flight_distance_m)))},
                        {"explored_volume_m3", statsJson(summarize(g.values(&sim::RunReport::explored_volume_m3)))},
                        {"coverage_ratio", statsJson(summarize(g.values(&sim::RunReport::coverage_ratio)))},
                        {"stops", statsJson(summarize(g.stops()))},
                        {"collisions_total", g.collisions()},
                        {"terminations", g.terminations()},
                        {"stage_ms", aggregateStages(g)},
                        {"handover_max", proto::handoverMaxToJson(g.handoverMax())},
                        {"max_speed_mps", g.maxOf(&sim::RunReport::max_speed_mps)},
                        {"max_acc_mps2", g.maxOf(&sim::RunReport::max_acc_mps2)},
                        {"max_yaw_rate_radps", g.maxOf(&sim::RunReport::max_yaw_rate_radps)},
                        {"runs", runs}});
    const double ratio = oracleRatio(g, oracle_s);
    groups_j.back()["oracle_ratio"] = std::isnan(ratio) ? json(nullptr) : json(ratio);
    if (g.method == kOracle) {
      groups_j.back()["tour_lower_bound_s"] = statsJson(summarize(oracleValues(g, "tour_lower_bound_s")));
      groups_j.back()["viewpoint_count"] = statsJson(summarize(oracleValues(g, "viewpoint_count")));
    }
    // The page: every run's volume curve; the first run's path and map per method.
    json& sj = page_scenes[g.scene];
    json curves = json::array();
    for (const auto* r : g.runs) {
      json c = json::array();
      const size_t stride = std::max<size_t>(1, r->report.progress.size() / 600);
      for (size_t i = 0; i < r->report.progress.size(); i += stride)
        c.push_back({std::round(r->report.progress[i].t_s * 10) / 10,
                     std::round(r->report.progress[i].explored_volume_m3 * 10) / 10});
      if (!r->report.progress.empty())
        c.push_back({r->report.progress.back().t_s, r->report.progress.back().explored_volume_m3});
      // The run's own report, relative to index.html (runs are in out/runs/LABEL).
      const std::string rel = r->dir.rfind(out + "/", 0) == 0 ? r->dir.substr(out.size() + 1) : r->dir;
      curves.push_back({{"seed", r->report.seed}, {"points", c}, {"href", rel + "/report.html"}});
    }
    const JobResult* first = g.runs.front();
    json path = json::array();
    const size_t stride = std::max<size_t>(1, first->report.flown.size() / 3000);
    for (size_t i = 0; i < first->report.flown.size(); i += stride)
      path.push_back({std::round(first->report.flown[i].p_W.x() * 100) / 100,
                      std::round(first->report.flown[i].p_W.y() * 100) / 100});
    sj["methods"].push_back({{"method", g.method},
                             {"curves", curves},
                             {"path", path},
                             {"seed", first->report.seed},
                             {"grid", {{"nx", first->nx}, {"ny", first->ny}, {"res", first->res}, {"cells", first->grid}}},
                             {"box", {{"min", {first->box.min_m.x(), first->box.min_m.y()}},
                                      {"max", {first->box.max_m.x(), first->box.max_m.y()}}}},
                             {"stages", aggregateStages(g)},
                             {"time", summarize(g.values(&sim::RunReport::exploration_time_s)).mean},
                             {"dist", summarize(g.values(&sim::RunReport::flight_distance_m)).mean},
                             {"vol", summarize(g.values(&sim::RunReport::explored_volume_m3)).mean}});
  }
  summary["groups"] = groups_j;
  {
    std::ofstream s(out + "/summary.json");
    if (!s) throw CommandError("cannot write '" + out + "/summary.json'");
    s << summary.dump(2) << "\n";
  }
  std::string table_md;
  {
    std::ifstream in(out + "/table.md");
    table_md.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::ofstream page(out + "/index.html");
  if (!page) throw CommandError("cannot write '" + out + "/index.html'");
  // The page is viewer/web/bench.html with its data and viewer/web/bench.js inlined (one file).
  std::string html, js;
  if (!viewer::webAsset("bench.html", &html) || !viewer::webAsset("bench.js", &js))
    throw CommandError("bench page templates missing from the build", kExitFailure);
  const std::string data = "const D = " + json({{"scenes", page_scenes}, {"args", summary["args"]}}).dump() +
                           ";\nconst TABLE = " + json(table_md).dump() + ";";
  replaceOnce(&html, "/*BENCH_DATA*/", data);
  replaceOnce(&html, "<script src=\"bench.js\"></script>", "<script>\n" + js + "</script>");
  page << html;
}

void runBench(const BenchArgs& args) {
  const sim::RunConfig config = loadRunConfig(args.config);
  {
    sim::RunOptions probe;
    parseComputeTime(args.compute_time, &probe);  // reject a bad value before any run
  }
  // Planners: names known to makePlanner or ablation names.
  const std::vector<std::string> planners = splitList(args.planners);
  if (planners.empty()) throw CommandError("--planners is empty");
  for (const auto& p : planners) {
    const auto known = planner::plannerNames();
    const auto abl = ablationNames();
    if (p == kOracle) {
      if (std::find(planners.begin(), planners.end(), "faep") == planners.end())
        throw CommandError("--planners: oracle needs faep in the same bench (its target is FAEP's median coverage ratio)");
      continue;
    }
    if (std::find(known.begin(), known.end(), p) == known.end() && std::find(abl.begin(), abl.end(), p) == abl.end()) {
      std::string names;
      for (const auto& n : known) names += (names.empty() ? "" : ", ") + n;
      for (const auto& n : abl) names += ", " + n;
      names += ", oracle";
      throw CommandError("unknown planner '" + p + "'; known: " + names);
    }
  }
  // Scenes: built-in names, or manifest/file paths (skipped with a message when absent).
  std::vector<std::string> scenes, skipped;
  const auto builtin = sim::builtinSceneNames();
  for (const auto& s : splitList(args.scenes)) {
    const bool is_builtin = std::find(builtin.begin(), builtin.end(), s) != builtin.end();
    if (!is_builtin && looksLikePath(s) && !fs::exists(s)) {
      std::fprintf(stderr, "faep bench: scene '%s' not found: skipped\n", s.c_str());
      skipped.push_back(s + " (not found)");
      continue;
    }
    if (!is_builtin) loadSceneOrThrow(s, config, 1);  // a bad name or file is bad input (exit 2), not failed runs
    scenes.push_back(s);
  }
  if (scenes.empty()) throw CommandError("no scene to run (all skipped)");

  std::vector<Job> jobs;
  for (const auto& s : scenes)
    for (const auto& p : planners)
      for (int seed = 1; seed <= args.seeds; ++seed) jobs.push_back({s, p, seed});
  std::error_code ec;
  fs::create_directories(args.out + "/runs", ec);
  if (ec) throw CommandError("cannot create '" + args.out + "/runs': " + ec.message());

  auto sceneLabel = [](const std::string& s) { return sanitize(fs::path(s).stem().string()); };
  const json config_json = proto::configToJson(config);
  std::vector<JobResult> results(jobs.size());
  std::vector<double> oracle_target(jobs.size(), 0.0);
  ProgressLine progress(jobs.size());
  // Runs the jobs whose index `pick` selects on args.jobs threads.
  auto runPhase = [&](const std::function<bool(size_t)>& pick) {
    std::vector<size_t> todo;
    for (size_t i = 0; i < jobs.size(); ++i)
      if (pick(i)) todo.push_back(i);
    std::atomic<size_t> next{0};
    auto worker = [&] {
      for (size_t n = next++; n < todo.size(); n = next++) {
        const size_t i = todo[n];
        const Job& j = jobs[i];
        const std::string label = sceneLabel(j.scene_arg) + "-" + sanitize(j.planner) + "-s" + std::to_string(j.seed);
        const std::string dir = args.out + "/runs/" + label;
        json key = runKey(j, args, config_json);
        if (j.planner == kOracle) key["target_coverage"] = oracle_target[i];
        progress.started(label);
        std::string stale;
        if (!(args.resume && readRunCache(dir, key, &results[i], &stale))) {
          if (args.resume) std::fprintf(stderr, "faep bench: %s runs again: %s\n", label.c_str(), stale.c_str());
          results[i] = runJob(j, args, config, dir, oracle_target[i]);
          // The page needs progress and a thinned path only.
          auto& flown = results[i].report.flown;
          if (flown.size() > 6000) {
            std::vector<sim::FlownSample> thin;
            const size_t stride = flown.size() / 3000;
            for (size_t k = 0; k < flown.size(); k += stride) thin.push_back(flown[k]);
            flown.swap(thin);
          }
          if (results[i].ok) {
            try {
              writeRunCache(results[i], key);
            } catch (const std::exception& e) {
              std::fprintf(stderr, "faep bench: %s (the run is kept, --resume will fly it again)\n", e.what());
            }
          }
        }
        progress.finished(label, results[i]);
      }
    };
    std::vector<std::thread> threads;
    const int n_threads = std::min<int>(args.jobs, static_cast<int>(todo.size()));
    for (int t = 0; t < n_threads; ++t) threads.emplace_back(worker);
    for (auto& t : threads) t.join();
  };
  runPhase([&](size_t i) { return jobs[i].planner != kOracle; });
  // The oracle's target per scene: FAEP's median final coverage ratio there.
  for (size_t i = 0; i < jobs.size(); ++i) {
    if (jobs[i].planner != kOracle) continue;
    std::vector<double> ratios;
    for (size_t k = 0; k < jobs.size(); ++k)
      if (jobs[k].scene_arg == jobs[i].scene_arg && jobs[k].planner == "faep" && results[k].ok)
        ratios.push_back(results[k].report.coverage_ratio);
    oracle_target[i] = ratios.empty() ? 0.99 : median(ratios);
  }
  runPhase([&](size_t i) { return jobs[i].planner == kOracle; });

  // Groups in the order given: scene, then method.
  std::vector<Group> groups;
  std::vector<const JobResult*> failed;
  for (const auto& s : scenes) {
    for (const auto& p : planners) {
      Group g;
      for (size_t i = 0; i < jobs.size(); ++i) {
        if (jobs[i].scene_arg != s || jobs[i].planner != p) continue;
        if (!results[i].ok) {
          failed.push_back(&results[i]);
          continue;
        }
        g.runs.push_back(&results[i]);
        g.scene = results[i].report.scene;
      }
      g.method = p;
      if (!g.runs.empty()) groups.push_back(g);
    }
  }
  writeTables(args.out, groups, args, skipped, failed);
  writeSummaryAndPage(args.out, groups, args, skipped, failed, config);
  std::ifstream in(args.out + "/table.md");
  std::cout << in.rdbuf();
  const size_t reused = static_cast<size_t>(std::count_if(results.begin(), results.end(), [](const JobResult& r) { return r.reused; }));
  std::printf("\nbench: %zu runs (%zu reused, %zu failed); %s/table.md, table.csv, summary.json, index.html\n",
              jobs.size(), reused, failed.size(), args.out.c_str());
  if (!failed.empty()) throw CommandError(std::to_string(failed.size()) + " run(s) failed", 1);
}

void setupBench(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  auto* sub = app.add_subcommand("bench", "Run scenes x planners x seeds and write the paper's Table I, summary and page");
  sub->add_option("--scenes", args->scenes,
                  "Comma-separated built-in scenes (office, outdoor, maze, city) or scene manifest paths (absent ones are "
                  "skipped)")
      ->capture_default_str();
  sub->add_option("--planners", args->planners,
                  "Comma-separated planners (classic, fuel, faep, nbvp, aeplanner), ablations (faep-no-sequence, "
                  "faep-no-heading, faep-no-guided, faep-no-dynamic-start) or oracle (with faep: the full-knowledge "
                  "tour to FAEP's median coverage ratio)")
      ->capture_default_str();
  sub->add_option("--seeds", args->seeds, "Seeds 1..N per scene and planner")
      ->capture_default_str()
      ->check(integerIn(1, 1000));
  sub->add_option("--jobs", args->jobs, "Runs in parallel (threads)")->capture_default_str()->check(integerIn(1, 256));
  sub->add_option("--out", args->out, "Output folder")->capture_default_str();
  sub->add_option("--time-limit-s", args->time_limit_s, "Simulated time limit per run (s)")
      ->capture_default_str()
      ->check(numberIn(0, kMaxSimTimeS, true));
  sub->add_option("--compute-time", args->compute_time,
                  "Planning latency charged in simulated time: measured, zero or seconds")
      ->capture_default_str();
  sub->add_flag("--resume", args->resume,
               "Reuse the runs DIR/runs already holds from a bench with the same options and configuration "
               "(an interrupted bench goes on where it stopped; a changed faep binary is not detected)");
  sub->add_option("--config", args->config, "JSON file with a partial configuration override (see faep config --dump)");
  sub->callback([args] { runBench(*args); });
}

}  // namespace

FAEP_COMMAND(bench, setupBench);

}  // namespace faep::cli
