// One session's recording file (PROTOCOL.md, "Recordings"): a header line, then one line per
// message, numbered in file order, timed from when the file was opened. Not here: the lines' text
// (the server encodes them with proto-json) and the sockets.
#pragma once

#include <chrono>
#include <cstdint>
#include <fstream>
#include <functional>
#include <mutex>
#include <string>

namespace faep::service {

class RecordingFile {
 public:
  RecordingFile(const std::string& path, const std::string& header_line);
  bool ok() const { return out_.good(); }
  // Seconds since the file was opened (a record's t_s).
  double elapsedS() const;
  // Thread-safe: line(seq) is the next record's text (without the newline), seq its number; it is
  // made, written and flushed under the lock, so the numbers follow the file order.
  void append(const std::function<std::string(uint64_t seq)>& line);

 private:
  std::mutex mu_;
  std::ofstream out_;
  uint64_t seq_ = 0;
  std::chrono::steady_clock::time_point start_;
};

// The file of a session in the recording folder: <record_dir>/session-<id>.ndjson.
std::string recordingPath(const std::string& record_dir, const std::string& session);

}  // namespace faep::service
