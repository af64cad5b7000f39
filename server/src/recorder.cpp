// The recording's encoding (recorder.h): header and records as JSON lines, attachments in base64.
// Not here: file order, flushing and the clock (service::RecordingFile), sockets.
#include "recorder.h"

#include "faep/proto/version.h"

namespace faep::server {

using proto::json;

namespace {

std::string headerLine(const std::string& session, double created_unix_s) {
  const json header = {{"format", "faep-recording/1"}, {"protocol", proto::kProtocolName}, {"session", session},
                       {"created_unix_s", created_unix_s}};
  return header.dump();
}

}  // namespace

Recorder::Recorder(const std::string& path, const std::string& session, double created_unix_s)
    : file_(path, headerLine(session, created_unix_s)) {}

void Recorder::write(const char* dir, const json& msg, const std::string& attachment) {
  json rec = {{"seq", 0}, {"t_s", file_.elapsedS()}, {"dir", dir}, {"msg", msg}};
  if (!attachment.empty()) rec["attachment_b64"] = proto::base64Encode(attachment);
  file_.append([&rec](uint64_t seq) {
    rec["seq"] = seq;
    return rec.dump(-1, ' ', false, json::error_handler_t::replace);
  });
}

}  // namespace faep::server
