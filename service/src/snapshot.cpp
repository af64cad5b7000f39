// Session snapshot files: the header encoded as one JSON line (nlohmann::json, behind snapshot.h),
// the map blob after it; the atomic write and the state folder's scan.
#include "faep/service/snapshot.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "faep/map/map_snapshot.h"

namespace faep::service {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "faep-session-snapshot/1";
constexpr int kPartialSnapshotAgeS = 300;  // listSnapshots: a partial snapshot older than this is a crash's

json vec3Json(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
Vec3 vec3From(const json& j) { return Vec3(j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()); }

// Writes path atomically: a temporary file beside it, fsync, rename over path, fsync the folder.
bool writeFileAtomic(const std::string& path, const std::string& header, const std::string& body, std::string* why) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) {
    if (why) *why = "cannot create " + tmp;
    return false;
  }
  bool ok = true;
  for (const std::string* part : {&header, &body}) {
    size_t off = 0;
    while (ok && off < part->size()) {
      const ssize_t w = ::write(fd, part->data() + off, part->size() - off);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) ok = false;
      else off += static_cast<size_t>(w);
    }
  }
  ok = ok && ::fsync(fd) == 0;
  ok = ::close(fd) == 0 && ok;
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    if (why) *why = "cannot write " + path;
    return false;
  }
  const std::string dir = std::filesystem::path(path).parent_path().string();
  const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return true;
}

json headerJson(const SessionSnapshot& s) {
  const PolicySnapshot& p = s.policy;
  return {{"format", kFormat},
          {"session", s.session},
          {"secret", s.secret},
          {"create_params", json::parse(s.create_params_json)},
          {"exploring", s.exploring},
          {"finished", s.finished},
          {"termination", s.termination},
          {"termination_detail", s.termination_detail},
          {"next_traj_id", s.next_traj_id},
          {"next_status_stamp", s.next_status_stamp},
          {"last_stamp", s.last_stamp},
          {"have_odom", s.have_odom},
          {"policy",
           {{"t_s", p.state.t_s}, {"p_W", vec3Json(p.state.p_W)}, {"v_W", vec3Json(p.state.v_W)},
            {"a_W", vec3Json(p.state.a_W)}, {"yaw_rad", p.state.yaw_rad}, {"yaw_rate_radps", p.state.yaw_rate_radps},
            {"last_success_s", p.last_success_s}, {"next_retry_s", p.next_retry_s}, {"termination", p.termination},
            {"replans", p.replans}, {"plan_failures", p.plan_failures}, {"frames", p.frames},
            {"late_plans", p.late_plans}}}};
}

// Throws json exceptions on a missing or mistyped field.
SessionSnapshot fromHeaderJson(const json& h) {
  SessionSnapshot s;
  s.create_params_json = h.at("create_params").dump();
  s.session = h.at("session").get<std::string>();
  s.secret = h.value("secret", "");  // older snapshots have none: not resumable
  s.exploring = h.at("exploring").get<bool>();
  s.finished = h.at("finished").get<bool>();
  s.termination = h.at("termination").get<std::string>();
  s.termination_detail = h.at("termination_detail").get<std::string>();
  s.next_traj_id = h.at("next_traj_id").get<int64_t>();
  s.next_status_stamp = h.at("next_status_stamp").get<double>();
  s.last_stamp = h.at("last_stamp").get<double>();
  s.have_odom = h.at("have_odom").get<bool>();
  const json& p = h.at("policy");
  PolicySnapshot& ps = s.policy;
  ps.state.t_s = p.at("t_s").get<double>();
  ps.state.p_W = vec3From(p.at("p_W"));
  ps.state.v_W = vec3From(p.at("v_W"));
  ps.state.a_W = vec3From(p.at("a_W"));
  ps.state.yaw_rad = p.at("yaw_rad").get<double>();
  ps.state.yaw_rate_radps = p.at("yaw_rate_radps").get<double>();
  ps.last_success_s = p.at("last_success_s").get<double>();
  ps.next_retry_s = p.at("next_retry_s").get<double>();
  ps.termination = p.at("termination").get<std::string>();
  ps.replans = p.at("replans").get<int>();
  ps.plan_failures = p.at("plan_failures").get<int>();
  ps.frames = p.at("frames").get<int>();
  ps.late_plans = p.at("late_plans").get<int>();
  return s;
}

}  // namespace

std::string snapshotPath(const std::string& state_dir, const std::string& session) {
  return state_dir + "/session-" + session + ".snap";
}

std::string sessionOfSnapshotPath(const std::string& path) {
  static const std::string kPrefix = "session-", kSuffix = ".snap";
  const std::string name = std::filesystem::path(path).filename().string();
  if (name.size() <= kPrefix.size() + kSuffix.size() || name.rfind(kPrefix, 0) != 0 ||
      name.compare(name.size() - kSuffix.size(), kSuffix.size(), kSuffix) != 0)
    return "";
  return name.substr(kPrefix.size(), name.size() - kPrefix.size() - kSuffix.size());
}

bool writeSnapshot(const std::string& path, const SessionSnapshot& snapshot, const map::OccupancyMap& map,
                   std::string* why) {
  const std::string header = headerJson(snapshot).dump() + "\n";
  return writeFileAtomic(path, header, map::serializeMapSnapshot(map), why);
}

bool readSnapshot(const std::string& path, SessionSnapshot* snapshot, std::string* map_blob, std::string* why) {
  std::ifstream in(path, std::ios::binary);
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t nl = content.find('\n');
  try {
    if (nl == std::string::npos) throw std::runtime_error("no header line");
    const json h = json::parse(content.substr(0, nl));
    if (h.value("format", "") != kFormat) throw std::runtime_error("not a session snapshot");
    *snapshot = fromHeaderJson(h);
  } catch (const std::exception& e) {
    if (why) *why = e.what();
    return false;
  }
  *map_blob = content.substr(nl + 1);
  return true;
}

bool listSnapshots(const std::string& state_dir, std::vector<std::string>* files, std::string* why) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(state_dir, ec);
  if (ec) {
    if (why) *why = ec.message();
    return false;
  }
  std::vector<fs::path> found;
  for (const auto& e : fs::directory_iterator(state_dir)) {
    const std::string name = e.path().filename().string();
    if (!sessionOfSnapshotPath(e.path().string()).empty()) found.push_back(e.path());
    // A snapshot cut short by a crash (session-<id>.snap.tmp), nobody else's files; only once
    // untouched for kPartialSnapshotAgeS: a younger one may be a write in progress (this server's
    // keeper, another fleet server), which deleting would make fail.
    if (name.rfind("session-", 0) == 0 && name.size() > 13 && name.compare(name.size() - 9, 9, ".snap.tmp") == 0) {
      const auto mtime = fs::last_write_time(e.path(), ec);
      if (!ec && fs::file_time_type::clock::now() - mtime > std::chrono::seconds(kPartialSnapshotAgeS))
        fs::remove(e.path(), ec);
    }
  }
  std::sort(found.begin(), found.end());
  files->clear();
  for (const auto& f : found) files->push_back(f.string());
  return true;
}

}  // namespace faep::service
