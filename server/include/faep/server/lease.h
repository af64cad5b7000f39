// Session leases in a state directory shared by several servers: a session belongs to the one
// server whose lease file DIR/session-<id>.lease names it and has not expired. Only the owner
// plans the session and writes its snapshot; another server takes the session over only when the
// lease was released (drain, session.close) or expired (the owner died). Not here: snapshots.
//
// The file is one JSON line {"owner": ID, "expires_unix_s": T, "secret": S} (S: the session's resume
// secret, which its snapshot beside it holds too, so that a server can tell a client with the right
// secret "retry, another server has it" and anyone else only "not found"; mode 0600). Creation is
// write-temp + link() (fails if the lease exists; never visible half-written), a renewal is write-temp + rename by the owner, and a takeover of an expired lease
// happens under DIR/session-<id>.lease.takeover (O_EXCL): its holder checks that the file is still
// the expired lease, removes it and creates its own (link()). Expiry is wall-clock time, so the
// servers' clocks must agree to well within the lease length (NTP does that in a cluster). Left
// open: an owner that stalls past its own expiry in the middle of a renewal could overwrite a fresh
// takeover; renewals run every lease_s / 4, long before expiry, and one past it is refused.
#pragma once

#include <map>
#include <mutex>
#include <string>

namespace faep::server {

struct LeaseInfo {
  std::string owner;
  double expires_unix_s = 0.0;
  std::string secret;
};

class LeaseStore {
 public:
  // lease_s: how long a lease lasts without renewal (the owner renews every lease_s / 4).
  LeaseStore(std::string dir, std::string owner, double lease_s);

  enum class Acquire { kTaken, kHeld, kError };
  // Takes the session's lease when it is free, expired or already ours. kHeld: another server's
  // live lease (holder gets it); kError: the file system refused (why says what).
  Acquire acquire(const std::string& session, const std::string& secret, LeaseInfo* holder, std::string* why);
  // Extends our lease; false when it is no longer ours (expired here, or another owner's file):
  // the session must then stop without writing anything. A write that failed leaves the lease as
  // it was (true, why says what failed; the next renewal tries again).
  bool renew(const std::string& session, std::string* why);
  // Gives the lease up (removes the file if it is still ours).
  void release(const std::string& session);
  // Ours, and its expiry (as we last wrote it) not yet passed.
  bool valid(const std::string& session) const;
  // The sessions we hold.
  std::map<std::string, double> held() const;  // session -> the expiry we wrote
  // The lease as on disk (false: no file or unreadable).
  bool read(const std::string& session, LeaseInfo* out) const;

  const std::string& owner() const { return owner_; }
  double leaseS() const { return lease_s_; }
  std::string path(const std::string& session) const;
  static double nowUnixS();

 private:
  bool createExclusive(const std::string& session, const std::string& secret, double expires, std::string* why);
  struct Held {
    double expires;
    std::string secret;
  };

  std::string dir_, owner_;
  double lease_s_;
  mutable std::mutex mu_;
  std::map<std::string, Held> held_;
};

}  // namespace faep::server
