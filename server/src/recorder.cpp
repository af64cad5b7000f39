// The recording's encoding (recorder.h): header and records as JSON lines. Attachments are kept as
// they arrived when already compressed (a `+zstd` depth frame: attachment_b64) and zstd-compressed
// otherwise (attachment_zstd_b64). Not here: file order, flushing and the clock (service::RecordingFile).
#include "recorder.h"

#include "faep/proto/depth_codec.h"
#include "faep/proto/version.h"

namespace faep::server {

using proto::json;

namespace {

std::string headerLine(const std::string& session, double created_unix_s) {
  const json header = {{"format", kRecordingFormat}, {"protocol", proto::kProtocolName}, {"session", session},
                       {"created_unix_s", created_unix_s}};
  return header.dump();
}

// A frame.depth whose encoding is already compressed (`16UC1+zstd`, `32FC1+zstd`).
bool compressedFrame(const json& msg) {
  if (!msg.is_object() || msg.value("method", "") != "frame.depth" || !msg.contains("params")) return false;
  const json& p = msg["params"];
  if (!p.is_object() || !p.contains("encoding") || !p["encoding"].is_string()) return false;
  proto::DepthWireEncoding e;
  return proto::parseDepthEncoding(p["encoding"].get<std::string>(), &e) && e.zstd;
}

}  // namespace

Recorder::Recorder(const std::string& path, const std::string& session, double created_unix_s)
    : file_(path, headerLine(session, created_unix_s)) {}

void Recorder::write(const char* dir, const json& msg, const std::string& attachment) {
  json rec = {{"seq", 0}, {"t_s", file_.elapsedS()}, {"dir", dir}, {"msg", msg}};
  // Compressed outside the file's lock: other threads' lines are not held up by it.
  if (!attachment.empty()) {
    if (compressedFrame(msg)) rec["attachment_b64"] = proto::base64Encode(attachment);
    else rec["attachment_zstd_b64"] = proto::base64Encode(proto::zstdCompress(attachment));
  }
  file_.append([&rec](uint64_t seq) {
    rec["seq"] = seq;
    return rec.dump(-1, ' ', false, json::error_handler_t::replace);
  });
}

}  // namespace faep::server
