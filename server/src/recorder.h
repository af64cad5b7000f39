// A session's recording, encoded: every message in or out becomes one faep-recording/2 line
// (PROTOCOL.md, "Recordings"; raw attachments zstd-compressed). Not here: the file's order and clock (service::RecordingFile), sockets.
#pragma once

#include <string>

#include "faep/proto/messages.h"
#include "faep/service/recording.h"

namespace faep::server {

// The format the recorder writes; `faep replay` also reads faep-recording/1 (attachments in base64 as sent).
inline constexpr const char* kRecordingFormat = "faep-recording/2";

class Recorder {
 public:
  Recorder(const std::string& path, const std::string& session, double created_unix_s);
  bool ok() const { return file_.ok(); }
  // Thread-safe. dir: "in" or "out".
  void write(const char* dir, const proto::json& msg, const std::string& attachment);

 private:
  service::RecordingFile file_;
};

}  // namespace faep::server
