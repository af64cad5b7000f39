// The recording file: its order (seq under a lock), its clock and its flushing; see recording.h.
#include "faep/service/recording.h"

namespace faep::service {

RecordingFile::RecordingFile(const std::string& path, const std::string& header_line) : out_(path) {
  start_ = std::chrono::steady_clock::now();
  out_ << header_line << '\n';
}

double RecordingFile::elapsedS() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void RecordingFile::append(const std::function<std::string(uint64_t seq)>& line) {
  std::lock_guard<std::mutex> lock(mu_);
  out_ << line(seq_++) << '\n';  // connection strand and session threads write: seq_ only under mu_
  out_.flush();
}

std::string recordingPath(const std::string& record_dir, const std::string& session) {
  return record_dir + "/session-" + session + ".ndjson";
}

}  // namespace faep::service
