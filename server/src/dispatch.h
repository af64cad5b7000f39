// The method table of faep/1: one function per method, params decoded and validated through
// proto-json, errors answered as typed error replies. Not here: sockets and queues (connection.h).
#pragma once

#include <map>
#include <memory>
#include <string>

#include "connection.h"
#include "faep/proto/messages.h"
#include "faep/server/framer.h"
#include "session_host.h"

namespace faep::server {

// One incoming request, checked: id an integer or a string (null when absent), params an object.
struct Request {
  const proto::json& msg;  // the whole message (for the recording)
  std::string method;
  proto::json id;
  bool has_id = false;
  proto::json params;
  std::string& attachment;  // the message's attachment (frame.depth takes it over)
};

// Connection strand: runs one framed message through the table; every failure becomes an error reply.
// False when the message was refused there (its error class in *refused_class); an error its
// session's worker answers later does not count.
bool handleMessage(Connection& c, FramedMessage& m, std::string* refused_class);

// session_methods.cpp: the methods addressed to one of the connection's sessions (params.session).
using SessionMethod = void (*)(Connection& c, const std::shared_ptr<Session>& s, const Request& req);
const std::map<std::string, SessionMethod>& sessionMethods();

}  // namespace faep::server
