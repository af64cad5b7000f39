// Session leases (faep/server/lease.h): create, renew, take over and release lease files.
#include "faep/server/lease.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace faep::server {

namespace {

std::string leaseLine(const std::string& owner, double expires, const std::string& secret) {
  return nlohmann::json{{"owner", owner}, {"expires_unix_s", expires}, {"secret", secret}}.dump() + "\n";
}

bool parseLease(const std::string& text, LeaseInfo* out) {
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (!j.is_object() || !j.contains("owner") || !j["owner"].is_string() || !j.contains("expires_unix_s") ||
      !j["expires_unix_s"].is_number())
    return false;
  out->owner = j["owner"].get<std::string>();
  out->expires_unix_s = j["expires_unix_s"].get<double>();
  out->secret = j.contains("secret") && j["secret"].is_string() ? j["secret"].get<std::string>() : "";
  return true;
}

bool readText(const std::string& path, std::string* text) {
  std::ifstream in(path);
  if (!in) return false;
  std::ostringstream ss;
  ss << in.rdbuf();
  *text = ss.str();
  return true;
}

// Writes text to fd completely and flushes it to the disk.
bool writeAll(int fd, const std::string& text) {
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return ::fsync(fd) == 0;
}

}  // namespace

LeaseStore::LeaseStore(std::string dir, std::string owner, double lease_s)
    : dir_(std::move(dir)), owner_(std::move(owner)), lease_s_(lease_s) {}

double LeaseStore::nowUnixS() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string LeaseStore::path(const std::string& session) const { return dir_ + "/session-" + session + ".lease"; }

bool LeaseStore::read(const std::string& session, LeaseInfo* out) const {
  std::string text;
  return readText(path(session), &text) && parseLease(text, out);
}

// Written to a temporary file first and linked into place: link() fails when the lease exists,
// and a reader never sees a half-written lease (an O_EXCL create would be visible empty).
bool LeaseStore::createExclusive(const std::string& session, const std::string& secret, double expires,
                                 std::string* why) {
  const std::string p = path(session);
  const std::string tmp = p + ".new." + owner_;
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) {
    if (why) *why = tmp + ": " + std::strerror(errno);
    return false;
  }
  const bool ok = writeAll(fd, leaseLine(owner_, expires, secret));
  ::close(fd);
  if (!ok) {
    ::unlink(tmp.c_str());
    if (why) *why = tmp + ": write failed";
    return false;
  }
  const int linked = ::link(tmp.c_str(), p.c_str());
  const int err = errno;
  ::unlink(tmp.c_str());
  if (linked != 0) {
    if (why && err != EEXIST) *why = p + ": " + std::strerror(err);
    return false;
  }
  std::lock_guard<std::mutex> lock(mu_);
  held_[session] = {expires, secret};
  return true;
}

LeaseStore::Acquire LeaseStore::acquire(const std::string& session, const std::string& secret, LeaseInfo* holder,
                                        std::string* why) {
  for (int attempt = 0; attempt < 3; ++attempt) {
    const double expires = nowUnixS() + lease_s_;
    std::string err;
    if (createExclusive(session, secret, expires, &err)) return Acquire::kTaken;
    if (!err.empty()) {
      if (why) *why = err;
      return Acquire::kError;
    }
    // The file exists: ours, live, or expired.
    LeaseInfo cur;
    std::string text;
    if (!readText(path(session), &text)) continue;  // removed meanwhile: try to create again
    const bool parsed = parseLease(text, &cur);
    if (parsed && cur.owner == owner_) {
      {
        std::lock_guard<std::mutex> lock(mu_);
        held_[session] = {cur.expires_unix_s, secret};
      }
      return renew(session, why) ? Acquire::kTaken : Acquire::kError;
    }
    if (parsed && cur.expires_unix_s > nowUnixS()) {
      if (holder) *holder = cur;
      return Acquire::kHeld;
    }
    // Expired (or torn by a crash mid-write). Only the holder of the takeover lock (created
    // O_EXCL) may remove a lease file; it checks again under the lock that the lease is still the
    // expired one, so a lease someone created meanwhile is never removed.
    const std::string lock = path(session) + ".takeover";
    const int lfd = ::open(lock.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (lfd < 0) {
      if (errno != EEXIST) {
        if (why) *why = lock + ": " + std::strerror(errno);
        return Acquire::kError;
      }
      // Another server is taking it over. A lock left by a server that died in the middle is
      // removed once it is much older than a takeover takes.
      struct stat st {};
      if (::stat(lock.c_str(), &st) == 0 && std::difftime(std::time(nullptr), st.st_mtime) > 10.0 + 2.0 * lease_s_)
        ::unlink(lock.c_str());
      if (holder && parsed) *holder = cur;
      return Acquire::kHeld;
    }
    ::close(lfd);
    std::string again;
    LeaseInfo now_cur;
    const bool still = readText(path(session), &again) && again == text;
    if (still) ::unlink(path(session).c_str());
    const bool took = still && createExclusive(session, secret, nowUnixS() + lease_s_, &err);
    if (!still && readText(path(session), &again) && parseLease(again, &now_cur) && holder) *holder = now_cur;
    ::unlink(lock.c_str());
    if (took) return Acquire::kTaken;
    if (!err.empty()) {
      if (why) *why = err;
      return Acquire::kError;
    }
    if (!still) return Acquire::kHeld;  // it changed before we had the lock: someone else's now
    // Removed but someone else's O_EXCL create came first: theirs.
    if (holder) read(session, holder);
    return Acquire::kHeld;
  }
  if (holder) read(session, holder);
  return Acquire::kHeld;
}

bool LeaseStore::renew(const std::string& session, std::string* why) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = held_.find(session);
    // Past our own expiry another server may already have taken it: never write again.
    if (it != held_.end() && it->second.expires <= nowUnixS()) {
      held_.erase(it);
      if (why) *why = "lease of " + session + " expired before it was renewed";
      return false;
    }
  }
  LeaseInfo cur;
  if (!read(session, &cur) || cur.owner != owner_) {
    std::lock_guard<std::mutex> lock(mu_);
    held_.erase(session);
    if (why) *why = "lease of " + session + " is no longer this server's";
    return false;
  }
  const double expires = nowUnixS() + lease_s_;
  std::string secret = cur.secret;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = held_.find(session);
    if (it != held_.end()) secret = it->second.secret;
  }
  const std::string tmp = path(session) + ".tmp." + owner_;
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0 || !writeAll(fd, leaseLine(owner_, expires, secret))) {
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    if (why) *why = tmp + ": " + std::strerror(errno);
    return true;  // still ours until the old expiry; the next renewal tries again
  }
  ::close(fd);
  if (::rename(tmp.c_str(), path(session).c_str()) != 0) {
    ::unlink(tmp.c_str());
    if (why) *why = path(session) + ": " + std::strerror(errno);
    return true;
  }
  std::lock_guard<std::mutex> lock(mu_);
  held_[session] = {expires, secret};
  return true;
}

void LeaseStore::release(const std::string& session) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!held_.erase(session)) return;
  }
  LeaseInfo cur;
  if (read(session, &cur) && cur.owner == owner_) ::unlink(path(session).c_str());
}

bool LeaseStore::valid(const std::string& session) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = held_.find(session);
  return it != held_.end() && it->second.expires > nowUnixS();
}

std::map<std::string, double> LeaseStore::held() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::map<std::string, double> out;
  for (const auto& [id, h] : held_) out[id] = h.expires;
  return out;
}

}  // namespace faep::server
