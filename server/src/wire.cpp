// Outgoing faep/1 lines (wire.h): the JSON line, attachment_bytes and the raw bytes after it.
// Not here: anything about the connection that sends them.
#include "wire.h"

namespace faep::server {

using proto::json;

std::string frame(json msg, const std::string& attachment) {
  if (!attachment.empty()) msg["attachment_bytes"] = attachment.size();
  std::string out = msg.dump(-1, ' ', false, json::error_handler_t::replace);
  out += '\n';
  out += attachment;
  return out;
}

json errorReply(const json& id, const proto::Error& e) { return {{"id", id}, {"error", proto::errorToJson(e)}}; }

}  // namespace faep::server
