// Servers sharing one --state-dir (server_impl.h, "Fleet"): the lease keeper thread, parking a
// detached session in the store, taking a session over on session.resume (from this server's parked
// copy or from the snapshot another server left), closing a parked copy, and collecting snapshots
// nobody owns or resumed within --idle-timeout-s. Not here: the lease files (lease.cpp).
#include <unistd.h>

#include <filesystem>
#include <system_error>

#include "connection.h"
#include "faep/server/secrets.h"
#include "faep/service/snapshot.h"
#include "server_impl.h"
#include "session_host.h"
#include "snapshot_store.h"

namespace faep::server {

namespace fs = std::filesystem;
using proto::ErrorClass;

namespace {

// How a snapshot file is now (false: gone).
bool fileStamp(const std::string& path, fs::file_time_type* mtime, uintmax_t* size) {
  std::error_code ec;
  *mtime = fs::last_write_time(path, ec);
  if (ec) return false;
  *size = fs::file_size(path, ec);
  return !ec;
}

std::string hostName() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof buf - 1) != 0) return "host";
  return buf;
}

}  // namespace

void Server::Impl::startFleet() {
  if (options.state_dir.empty() || !(options.lease_s > 0)) return;
  // The owner id names this process uniquely among the servers sharing the store.
  const std::string owner = hostName() + "-" + std::to_string(::getpid()) + "-" + randomHex128().substr(0, 8);
  leases = std::make_shared<LeaseStore>(options.state_dir, owner, options.lease_s);
  keeper = std::thread([this] { keeperLoop(); });
}

void Server::Impl::stopFleet() {
  if (!keeper.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(keeper_mu);
    keeper_stop = true;
  }
  keeper_cv.notify_all();
  keeper.join();
}

void Server::Impl::keeperLoop() {
  const auto period = std::chrono::duration<double>(std::max(0.02, options.lease_s / 4.0));
  auto next_gc = std::chrono::steady_clock::now();
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(keeper_mu);
      if (keeper_cv.wait_for(lock, period, [&] { return keeper_stop; })) return;
    }
    for (const auto& [id, expiry] : leases->held()) {
      (void)expiry;
      std::string why;
      if (leases->renew(id, &why)) {
        if (!why.empty()) log.log(LogLevel::kWarn, "lease.renew_failed", {{"session", id}, {"reason", why}});
        continue;
      }
      // Another server may own it now: stop this copy without touching its files.
      std::shared_ptr<Session> s;
      {
        std::lock_guard<std::mutex> lock(mu);
        auto it = sessions.find(id);
        if (it != sessions.end()) s = it->second;
      }
      log.log(LogLevel::kWarn, "session.lease_lost", {{"session", id}, {"reason", why}});
      if (s) {
        s->keep_files = true;
        closeSession(id, "lease lost: " + why);
      }
    }
    if (options.idle_timeout_s > 0 && std::chrono::steady_clock::now() >= next_gc) {
      collectOrphans();
      next_gc = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    }
  }
}

// Snapshots no server holds a copy or lease of (a server that crashed with parked sessions) are
// removed once untouched for --idle-timeout-s, as a detached session would have expired.
void Server::Impl::collectOrphans() {
  std::vector<std::string> files;
  std::string err;
  if (!service::listSnapshots(options.state_dir, &files, &err)) return;
  const auto now = fs::file_time_type::clock::now();
  for (const auto& f : files) {
    const std::string id = service::sessionOfSnapshotPath(f);
    if (id.empty()) continue;
    {
      std::lock_guard<std::mutex> lock(mu);
      if (sessions.count(id)) continue;
    }
    fs::file_time_type mtime;
    uintmax_t size = 0;
    if (!fileStamp(f, &mtime, &size)) continue;
    if (std::chrono::duration<double>(now - mtime).count() <= options.idle_timeout_s) continue;
    if (leases->acquire(id, "", nullptr, nullptr) != LeaseStore::Acquire::kTaken) continue;
    std::error_code ec;
    fs::remove(f, ec);
    leases->release(id);
    log.log(LogLevel::kInfo, "snapshot.expired", {{"session", id}, {"file", f}});
  }
}

void Server::Impl::parkSession(const std::shared_ptr<Session>& s) {
  auto impl = shared_from_this();
  s->post([impl, s] {
    std::lock_guard<std::mutex> park(s->park_mu);
    {
      std::lock_guard<std::mutex> lock(impl->mu);
      if (!s->detached || !impl->sessions.count(s->id)) return;  // resumed or closed meanwhile
    }
    snapshotNow(*s);
    fileStamp(s->snapshot_path, &s->parked_mtime, &s->parked_size);
    s->parked = true;
    impl->leases->release(s->id);
    impl->log.log(LogLevel::kInfo, "session.parked", {{"session", s->id}, {"file", s->snapshot_path}});
  });
}

bool Server::Impl::claimForRestore(const Session& s, const std::string& file) {
  LeaseInfo holder;
  std::string why;
  const auto r = leases->acquire(s.id, s.secret, &holder, &why);
  if (r == LeaseStore::Acquire::kTaken) return true;
  log.log(LogLevel::kInfo, "snapshot.leased",
          {{"file", file}, {"holder", holder.owner}, {"reason", r == LeaseStore::Acquire::kHeld ? "held by another server" : why}});
  return false;
}

void Server::Impl::parkRestored(Session& s) {
  fileStamp(s.snapshot_path, &s.parked_mtime, &s.parked_size);
  s.parked = true;
  leases->release(s.id);
}

void Server::Impl::claimForClose(Session& s) {
  if (s.keep_files || leases->valid(s.id)) return;
  // A parked copy: its file may be another server's by now; remove it only with the lease.
  if (leases->acquire(s.id, s.secret, nullptr, nullptr) != LeaseStore::Acquire::kTaken) s.keep_files = true;
}

void Server::Impl::dropCopy(const std::shared_ptr<Session>& s) {
  {
    std::lock_guard<std::mutex> lock(mu);
    auto it = sessions.find(s->id);
    if (it != sessions.end() && it->second == s) sessions.erase(it);
  }
  s->keep_files = true;
  s->shutdown();
}

std::shared_ptr<Session> Server::Impl::claimForResume(const std::string& sid, const std::string& secret,
                                                      bool* attached) {
  *attached = false;
  const auto not_found = [&] {
    proto::fail(ErrorClass::kSessionNotFound,
                "params.session, params.secret: no session of yours with this id and secret on this server",
                {{"field", "params.session"}});
  };
  if (secret.empty()) not_found();
  std::shared_ptr<Session> existing;
  {
    std::lock_guard<std::mutex> lock(mu);
    auto it = sessions.find(sid);
    if (it != sessions.end()) {
      // A copy here knows the session's secret (it never changes): a caller without it is refused
      // before the lease is touched (acquiring our own lease would hand it to the caller).
      if (!constantTimeEquals(secret, it->second->secret)) not_found();
      existing = it->second;
    }
  }
  if (existing) {
    std::unique_lock<std::mutex> park(existing->park_mu);
    std::lock_guard<std::mutex> lock(mu);
    if (!existing->detached) return existing;  // a live connection's: the caller refuses
    if (!existing->parked) {  // detached, its lease still ours (the park task has not run): take it
      existing->detached = false;
      *attached = true;
      return existing;
    }
  }
  LeaseInfo holder;
  std::string why;
  const auto r = leases->acquire(sid, secret, &holder, &why);
  if (r == LeaseStore::Acquire::kError)
    proto::fail(ErrorClass::kInternalError, "session.resume: the state store refused: " + why);
  if (r == LeaseStore::Acquire::kHeld) {
    if (existing) dropCopy(existing);  // another server took it over: this copy is stale
    if (!constantTimeEquals(secret, holder.secret)) not_found();
    const double retry = std::max(0.0, holder.expires_unix_s - LeaseStore::nowUnixS());
    proto::fail(ErrorClass::kWrongState,
                "params.session: '" + sid + "' is planned by another server (its lease runs " + std::to_string(retry) +
                    " s more unless renewed); retry, or resume it there",
                {{"field", "params.session"}, {"retry_after_s", retry}});
  }
  const std::string file = service::snapshotPath(options.state_dir, sid);
  if (existing) {
    fs::file_time_type mtime;
    uintmax_t size = 0;
    if (fileStamp(file, &mtime, &size) && mtime == existing->parked_mtime && size == existing->parked_size) {
      std::lock_guard<std::mutex> park(existing->park_mu);
      std::lock_guard<std::mutex> lock(mu);
      if (sessions.count(sid) && sessions[sid] == existing) {
        existing->parked = false;  // nobody touched it since this copy parked it: use the copy
        existing->detached = false;
        *attached = true;
        return existing;
      }
    }
    dropCopy(existing);
  }
  std::error_code ec;
  if (!fs::exists(file, ec)) {
    leases->release(sid);
    not_found();
  }
  std::shared_ptr<Session> s;
  try {
    s = restoreSession(file, options);
  } catch (const proto::ProtocolError&) {
    leases->release(sid);
    throw;
  } catch (const std::exception& e) {
    leases->release(sid);
    proto::fail(ErrorClass::kInternalError, "session.resume: snapshot of '" + sid + "' unreadable: " + e.what());
  }
  if (s->secret.empty() || !constantTimeEquals(secret, s->secret)) {
    leases->release(sid);
    not_found();
  }
  s->leases = leases;
  {
    std::lock_guard<std::mutex> lock(mu);
    if (static_cast<int>(sessions.size()) >= options.max_sessions) {
      leases->release(sid);
      proto::fail(ErrorClass::kSessionLimit,
                  "the server already runs " + std::to_string(sessions.size()) + " sessions (--max-sessions)",
                  {{"max_sessions", options.max_sessions}});
    }
    s->detached = false;
    sessions[sid] = s;
  }
  *attached = true;
  watchFailures(s);
  s->startWorker();
  if (s->ingest) s->startPlanner();
  log.log(LogLevel::kInfo, "session.adopted", {{"session", sid}, {"frames", s->frames.load()}, {"file", file}});
  return s;
}

}  // namespace faep::server
