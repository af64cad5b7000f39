// The server's snapshot store: a Session's state to and from service::SessionSnapshot files in
// --state-dir (Server::Impl::restoreSnapshots is here too). Not here: the file format (service), sockets.
#pragma once

#include "faep/server/server.h"
#include "session_host.h"

namespace faep::server {

// Worker thread (or before the worker starts): writes the session's snapshot now (atomically). In
// live mode the policy is the planner thread's last published one, with the odometry and frame
// count of the ingesting side, whose map is the one written.
void snapshotNow(Session& s);
// Worker thread: snapshotNow when the session changed and the snapshot interval has passed.
void snapshotIfDue(Session& s);
// A session rebuilt from the snapshot file, detached, its threads not started (throws with why).
std::shared_ptr<Session> restoreSession(const std::string& file, const ServerOptions& options);

}  // namespace faep::server
