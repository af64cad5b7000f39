// The server's event log (log.h): level filter, text and JSON-lines formats, UTC timestamps.
#include "log.h"

#include <chrono>
#include <ctime>

namespace faep::server {

bool parseLogLevel(const std::string& s, LogLevel* out) {
  static const std::pair<const char*, LogLevel> kLevels[] = {
      {"error", LogLevel::kError}, {"warn", LogLevel::kWarn}, {"info", LogLevel::kInfo}, {"debug", LogLevel::kDebug}};
  for (const auto& [name, l] : kLevels)
    if (s == name) return *out = l, true;
  return false;
}

bool parseLogFormat(const std::string& s, LogFormat* out) {
  if (s == "text") return *out = LogFormat::kText, true;
  if (s == "json") return *out = LogFormat::kJson, true;
  return false;
}

const char* toString(LogLevel l) {
  switch (l) {
    case LogLevel::kError: return "error";
    case LogLevel::kWarn: return "warn";
    case LogLevel::kInfo: return "info";
    case LogLevel::kDebug: return "debug";
  }
  return "?";
}

namespace {

// ISO 8601 UTC with milliseconds: 2026-12-17T12:00:00.123Z.
std::string utcNow() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const int ms = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[80];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
  return buf;
}

}  // namespace

std::string Logger::format(LogLevel l, const std::string& event, const proto::json& fields) const {
  if (format_ == LogFormat::kJson) {
    proto::json j = {{"ts", utcNow()}, {"level", toString(l)}, {"event", event}};
    for (const auto& [k, v] : fields.items()) j[k] = v;
    return j.dump(-1, ' ', false, proto::json::error_handler_t::replace);
  }
  std::string line = utcNow() + " " + toString(l) + " " + event;
  for (const auto& [k, v] : fields.items())
    line += " " + k + "=" +
            (v.is_string() && v.get<std::string>().find_first_of(" \"=") == std::string::npos
                 ? v.get<std::string>()
                 : v.dump(-1, ' ', false, proto::json::error_handler_t::replace));  // quoted when it has spaces
  return line;
}

void Logger::log(LogLevel l, const std::string& event, const proto::json& fields) {
  if (!enabled(l)) return;
  const std::string line = format(l, event, fields) + "\n";
  std::lock_guard<std::mutex> lock(mu_);
  std::fwrite(line.data(), 1, line.size(), out_);
  std::fflush(out_);
}

}  // namespace faep::server
