// Snapshots of server sessions (snapshot_store.h): what a Session puts in one, and the restore of
// every snapshot in --state-dir at start. Not here: the file format (service/snapshot.h), sockets.
#include "snapshot_store.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include "faep/proto/messages.h"
#include "faep/service/snapshot.h"
#include "server_impl.h"
#include "session_factory.h"

namespace faep::server {

void snapshotNow(Session& s) {
  if (s.snapshot_path.empty() || !s.planning) return;
  s.dirty = false;  // before reading: a change made meanwhile (live planner thread) marks it again
  service::SessionSnapshot snap;
  {
    std::lock_guard<std::mutex> lock(s.shared_mu);
    snap.policy = s.ingest ? s.policy : s.planning->policySnapshot();
    if (s.ingest) {
      snap.policy.state = s.odom;
      snap.policy.frames = s.ingest->frames();
    }
    snap.session = s.id;
    snap.secret = s.secret;
    snap.create_params_json = s.create_params_json;
    snap.exploring = s.exploring;
    snap.finished = s.finished;
    snap.termination = s.termination;
    snap.termination_detail = s.termination_detail;
    snap.next_traj_id = s.next_traj_id;
    snap.next_status_stamp = s.next_status_stamp;
    snap.last_stamp = s.last_stamp;
    snap.have_odom = s.have_odom;
  }
  std::string why;
  const map::OccupancyMap& m = s.ingest ? s.ingest->map() : s.planning->map();
  if (!service::writeSnapshot(s.snapshot_path, snap, m, &why))
    std::fprintf(stderr, "faep serve: snapshot of %s failed: %s\n", s.id.c_str(), why.c_str());
  s.last_snapshot = std::chrono::steady_clock::now();
}

void snapshotIfDue(Session& s) {
  if (s.snapshot_path.empty() || !s.dirty) return;
  if (std::chrono::duration<double>(std::chrono::steady_clock::now() - s.last_snapshot).count() >= s.snapshot_interval_s)
    snapshotNow(s);
}

namespace {

// A session rebuilt from a snapshot, detached, with its threads not yet started (throws with why).
std::shared_ptr<Session> restoreSession(const std::string& file, const ServerOptions& options) {
  service::SessionSnapshot snap;
  std::string map_blob, err;
  if (!service::readSnapshot(file, &snap, &map_blob, &err)) throw std::runtime_error(err);
  proto::json config_json;
  auto s = buildSession(proto::json::parse(snap.create_params_json), options, &config_json);
  s->id = snap.session;
  s->secret = snap.secret;
  s->exploring = snap.exploring;
  s->exploring_flag = s->exploring;
  s->finished = snap.finished;
  s->termination = snap.termination;
  s->termination_detail = snap.termination_detail;
  s->next_traj_id = snap.next_traj_id;
  s->next_status_stamp = snap.next_status_stamp;
  s->last_stamp = snap.last_stamp;
  s->have_odom = snap.have_odom;
  s->odom_wall = std::chrono::steady_clock::now();
  const service::PolicySnapshot& ps = snap.policy;
  if (!s->planning->restore(ps, map_blob, &err)) throw std::runtime_error(err);
  if (s->ingest) {
    if (!s->ingest->restore(map_blob, ps.frames, &err)) throw std::runtime_error(err);
    s->odom = ps.state;
    s->policy = ps;
    s->planner_frames = ps.frames;
    s->planner_frontiers = s->planning->planner().frontierCount();
  }
  s->frames = ps.frames;
  s->replans = ps.replans;
  s->snapshot_path = file;
  s->snapshot_interval_s = options.snapshot_interval_s;
  s->detached = true;
  s->detached_since = std::chrono::steady_clock::now();
  return s;
}

}  // namespace

bool Server::Impl::restoreSnapshots(std::string* why) {
  std::vector<std::string> files;
  std::string err;
  if (!service::listSnapshots(options.state_dir, &files, &err)) {
    if (why) *why = "--state-dir " + options.state_dir + ": " + err;
    return false;
  }
  for (const auto& f : files) {
    try {
      auto s = restoreSession(f, options);
      const std::string& id = s->id;
      sessions[id] = s;
      watchFailures(s);
      s->startWorker();
      if (s->ingest) s->startPlanner();
      ++restored;
      log.log(LogLevel::kInfo, "session.restored",
              {{"session", id}, {"frames", s->frames.load()}, {"explored_volume_m3", s->planning->map().exploredVolumeM3()},
               {"file", f}});
    } catch (const proto::ProtocolError& e) {
      log.log(LogLevel::kWarn, "snapshot.skipped", {{"file", f}, {"reason", e.error.message}});
    } catch (const std::exception& e) {
      log.log(LogLevel::kWarn, "snapshot.skipped", {{"file", f}, {"reason", e.what()}});
    }
  }
  return true;
}

}  // namespace faep::server
