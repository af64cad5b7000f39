// Outgoing faep/1 lines: a message and its attachment framed for the socket, and error replies.
// Not here: queues, sockets and sessions (connection.h).
#pragma once

#include <string>

#include "faep/proto/messages.h"

namespace faep::server {

// A line plus its attachment, ready for the socket.
std::string frame(proto::json msg, const std::string& attachment);
proto::json errorReply(const proto::json& id, const proto::Error& e);

}  // namespace faep::server
