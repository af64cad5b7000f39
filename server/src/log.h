// The server's event log (`faep serve --log-level/--log-format`): one line per event on stderr,
// text (`time level event key=value ...`) or JSON lines. Not here: what the events are (callers).
#pragma once

#include <cstdio>
#include <mutex>
#include <string>

#include "faep/proto/messages.h"

namespace faep::server {

enum class LogLevel { kError = 0, kWarn = 1, kInfo = 2, kDebug = 3 };
enum class LogFormat { kText, kJson };

// "error" | "warn" | "info" | "debug"; false for anything else.
bool parseLogLevel(const std::string& s, LogLevel* out);
// "text" | "json"; false for anything else.
bool parseLogFormat(const std::string& s, LogFormat* out);
const char* toString(LogLevel l);

class Logger {
 public:
  Logger(LogLevel level, LogFormat format, std::FILE* out = stderr) : level_(level), format_(format), out_(out) {}
  bool enabled(LogLevel l) const { return static_cast<int>(l) <= static_cast<int>(level_); }
  // One line: {"ts", "level", "event", fields...} (fields: a JSON object). Thread-safe.
  void log(LogLevel l, const std::string& event, const proto::json& fields = proto::json::object());
  // The line log() writes, without the newline (for tests).
  std::string format(LogLevel l, const std::string& event, const proto::json& fields) const;

 private:
  LogLevel level_;
  LogFormat format_;
  std::FILE* out_;
  std::mutex mu_;
};

}  // namespace faep::server
