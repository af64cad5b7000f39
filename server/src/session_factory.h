// session.create's params -> a Session (configuration, mode, compute time, limits), decoded and
// validated through proto-json. Not here: registering it, threads, sockets.
#pragma once

#include <memory>

#include "faep/proto/messages.h"
#include "faep/server/server.h"
#include "session_host.h"

namespace faep::server {

// session.create's params checked (cheap: nothing is allocated; throws ProtocolError with the
// typed error): what buildSession needs.
struct SessionRecipe {
  service::PlanningSessionConfig cfg;
  std::string mode, planner_name, create_params_json;
  double sample_rate_hz = 20.0, status_interval_s = 1.0;
  proto::json config_json;  // the effective configuration, for the reply
  std::shared_ptr<SessionObserver> observer;  // ServerOptions::observer (faep serve --http)
};
SessionRecipe checkSession(const proto::json& params, const ServerOptions& options);
// The session of a recipe (allocates its map and planner; may take a while): not yet registered,
// no id, no worker.
std::shared_ptr<Session> buildSession(const SessionRecipe& recipe);
// Both. *config_out: the effective configuration for the reply.
std::shared_ptr<Session> buildSession(const proto::json& params, const ServerOptions& options, proto::json* config_out);

}  // namespace faep::server
