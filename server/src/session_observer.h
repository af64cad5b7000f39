// The one hook through which code outside the server's internals watches its sessions (the http
// viewer, http_view.cpp). Session calls it on the thread that owns session.planning.
#pragma once

namespace faep::server {

class Session;

class SessionObserver {
 public:
  virtual ~SessionObserver() = default;
  // After each task of the thread that owns s.planning (the worker in lockstep, the planner thread
  // in live mode); not once the session is stopping.
  virtual void afterTask(Session& s) = 0;
  // The session is shutting down (after its threads stopped, unless it was shut down from one of
  // them); may come more than once. afterTask is not called for it again.
  virtual void closed(Session& s) = 0;
};

}  // namespace faep::server
