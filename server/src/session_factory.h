// session.create's params -> a Session (configuration, mode, compute time, limits), decoded and
// validated through proto-json. Not here: registering it, threads, sockets.
#pragma once

#include <memory>

#include "faep/proto/messages.h"
#include "faep/server/server.h"
#include "session_host.h"

namespace faep::server {

// A session from session.create's params (throws ProtocolError with the typed error); not yet
// registered, no id, no worker. *config_out: the effective configuration for the reply.
std::shared_ptr<Session> buildSession(const proto::json& params, const ServerOptions& options, proto::json* config_out);

}  // namespace faep::server
