// Structured libFuzzer target over whole sessions through the real server code path (issue #19):
// an in-process faep::server::Server on loopback; each input is decoded into a sequence of
// session.create / odometry / frame.depth / frame.points / explore.start / explore.stop / stats /
// frontiers.get / map.get / session.close requests whose numbers come from a pool of random,
// extreme and non-finite values (NaN and inf travel as bare tokens, which JSON does not have).
// The connection sends them and waits for every reply (bounded); a crash, sanitizer report or
// hang (libFuzzer -timeout) of the server is a finding.
#include <arpa/inet.h>
#include <fuzzer/FuzzedDataProvider.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "faep/server/server.h"

namespace {

// One server for the whole run (small limits so that inputs stay fast).
uint16_t serverPort() {
  static uint16_t port = [] {
    faep::server::ServerOptions o;
    o.port = 0;
    o.max_sessions = 4;
    o.max_map_voxels = 200000;
    o.max_line_bytes = 1 << 16;
    o.max_attachment_bytes = 1 << 16;
    o.max_request_rate_hz = 0;
    o.idle_timeout_s = 30;
    // A line per connection would be most of the run; FAEP_FUZZ_DEBUG=1 (replaying one input): all.
    o.log_level = std::getenv("FAEP_FUZZ_DEBUG") ? "debug" : "error";
    static auto srv = std::make_unique<faep::server::Server>(o);
    std::string why;
    if (!srv->start(&why)) {
      std::fprintf(stderr, "fuzz_session: %s\n", why.c_str());
      std::abort();
    }
    static std::thread io([] { srv->run(); });
    // At exit (libFuzzer's -max_total_time ends with exit()), stop the server and join its I/O thread
    // before the statics are destroyed: a detached thread still in run() would use the freed server.
    std::atexit([] {
      srv->stop("fuzz_session exit");
      if (io.joinable()) io.join();
    });
    return srv->port();
  }();
  return port;
}

// A number from the input: small ordinary values, extremes, or the non-finite tokens.
std::string number(FuzzedDataProvider& in) {
  static const char* kExtreme[] = {"0", "-0", "1e308", "-1e308", "2e307", "1e-308", "1e-307", "1e15", "-1e15",
                                   "18446744073709551615", "4294967298", "-9223372036854775808", "NaN", "Infinity",
                                   "-Infinity", "1e400", "0.01", "1000", "5e4"};
  switch (in.ConsumeIntegralInRange<int>(0, 3)) {
    case 0: return kExtreme[in.ConsumeIntegralInRange<size_t>(0, sizeof kExtreme / sizeof *kExtreme - 1)];
    case 1: return std::to_string(in.ConsumeIntegralInRange<int>(-10, 10));
    default: {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.6g", in.ConsumeFloatingPointInRange<double>(-5.0, 5.0));
      return buf;
    }
  }
}
std::string vec3(FuzzedDataProvider& in) { return "[" + number(in) + ", " + number(in) + ", " + number(in) + "]"; }
// An ordinary value most of the time, so that sessions get far enough to plan.
std::string maybe(FuzzedDataProvider& in, const std::string& ordinary) { return in.ConsumeBool() ? ordinary : number(in); }

std::string createLine(FuzzedDataProvider& in, int id) {
  static const char* kPlanners[] = {"classic", "fuel", "faep"};
  const std::string planner = kPlanners[in.ConsumeIntegralInRange<int>(0, 2)];
  std::string cfg = R"({"limits": {"max_vel_mps": )" + maybe(in, "1") + R"(, "max_acc_mps2": )" + maybe(in, "1") +
                    R"(}, "sensing": {"pixel_skip": )" + maybe(in, "1") + "}}";
  return R"({"id": )" + std::to_string(id) + R"(, "method": "session.create", "params": {"planner": ")" + planner +
         R"(", "exploration_box": {"min": [-2, -2, 0], "max": [2, 2, )" + maybe(in, "2") + R"(]}, "camera": {"width": 8, "height": 6, "fx": )" +
         maybe(in, "4.8") + R"(, "fy": 5.2, "cx": 4, "cy": 3}, "sample_rate_hz": )" + maybe(in, "20") +
         R"(, "config": )" + cfg + "}}\n";
}

std::string sessionLine(FuzzedDataProvider& in, int id, double* stamp) {
  *stamp += in.ConsumeFloatingPointInRange<double>(0.0, 1.0);
  char st[32];
  std::snprintf(st, sizeof st, "%.6f", *stamp);
  const std::string stamp_s = in.ConsumeIntegralInRange<int>(0, 9) == 0 ? number(in) : std::string(st);
  const std::string head = R"({"id": )" + std::to_string(id) + R"(, "method": ")";
  const std::string ses = R"("session": "$S", )";
  switch (in.ConsumeIntegralInRange<int>(0, 9)) {
    case 0:
    case 1:
      return head + R"(odometry", "params": {)" + ses + R"("stamp": )" + stamp_s + R"(, "position": )" +
             maybe(in, "[0, 0, 1]") + R"(, "velocity": )" + maybe(in, "[0, 0, 0]") + R"(, "yaw": )" + maybe(in, "0") + "}}\n";
    case 2:
    case 3: {
      std::string att(96, '\0');
      for (char& c : att) c = static_cast<char>(in.ConsumeIntegral<uint8_t>());
      return head + R"(frame.depth", "params": {)" + ses + R"("stamp": )" + stamp_s +
             R"(, "pose": {"position": )" + maybe(in, "[0, 0, 1]") +
             R"(, "orientation": [0.5, -0.5, 0.5, -0.5]}, "encoding": "16UC1", "width": 8, "height": 6}, "attachment_bytes": 96})" "\n" +
             att;
    }
    case 4:
    case 5: {
      std::string pts;
      const int n = in.ConsumeIntegralInRange<int>(0, 12);
      for (int i = 0; i < n; ++i) pts += (i ? ", " : "") + (in.ConsumeBool() ? vec3(in) : std::string("[1.5, 0.2, 1]"));
      return head + R"(frame.points", "params": {)" + ses + R"("stamp": )" + stamp_s + R"(, "origin": )" +
             maybe(in, "[0, 0, 1]") + R"(, "points": [)" + pts + "]}}\n";
    }
    case 6: return head + (in.ConsumeBool() ? "explore.start" : "explore.stop") + R"(", "params": {"session": "$S"}})" "\n";
    case 7: return head + (in.ConsumeBool() ? "stats" : "frontiers.get") + R"(", "params": {"session": "$S"}})" "\n";
    case 8: return head + R"(map.get", "params": {"session": "$S", "encoding": "base64"}})" "\n";
    default: return head + R"(session.close", "params": {"session": "$S"}})" "\n";
  }
}

class Conn {
 public:
  explicit Conn(uint16_t port) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    timeval tv{10, 0};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) std::abort();
  }
  ~Conn() { close(fd_); }
  void send(const std::string& s) {
    if (std::getenv("FAEP_FUZZ_DEBUG")) std::fprintf(stderr, "fuzz_session > %.300s\n", s.c_str());
    (void)::send(fd_, s.data(), s.size(), MSG_NOSIGNAL);
  }
  // Reads until a line containing one of `needles` (or EOF / 10 s without bytes); returns it.
  std::string waitFor(const std::vector<std::string>& needles) {
    for (;;) {
      size_t nl;
      while ((nl = buf_.find('\n')) != std::string::npos) {
        std::string line = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        if (std::getenv("FAEP_FUZZ_DEBUG")) std::fprintf(stderr, "fuzz_session < %.300s\n", line.c_str());
        for (const auto& needle : needles)
          if (line.find(needle) != std::string::npos) return line;
      }
      char b[65536];
      const ssize_t n = recv(fd_, b, sizeof b, 0);
      if (n <= 0) return "";
      buf_.append(b, static_cast<size_t>(n));
    }
  }

 private:
  int fd_ = -1;
  std::string buf_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  Conn c(serverPort());
  c.waitFor({"\"hello\""});
  c.send(R"({"id": 0, "method": "hello", "params": {"protocol": "faep/1"}})" "\n");
  c.send(createLine(in, 1));
  // The create's reply, or its parse_error (id null) when a non-finite token made the line unreadable.
  const std::string created = c.waitFor({"\"id\":1,", "\"id\":1}", "\"id\":null"});
  std::string sid = "none";
  const size_t k = created.find("\"session\":\"");
  if (k != std::string::npos) sid = created.substr(k + 11, created.find('"', k + 11) - (k + 11));
  double stamp = 0.0;
  int id = 2;
  const int ops = in.ConsumeIntegralInRange<int>(1, 24);
  for (; id < 2 + ops && in.remaining_bytes() > 0; ++id) {
    std::string line = sessionLine(in, id, &stamp);
    for (size_t p; (p = line.find("$S")) != std::string::npos;) line.replace(p, 2, sid);
    c.send(line);
  }
  // Every request gets a reply: wait for the last one (a reply or a typed error). The session is
  // closed first, so that the next input finds a free slot (--max-sessions) however fast it comes.
  c.send(R"({"id": 999998, "method": "session.close", "params": {"session": ")" + sid + "\"}}\n");
  c.send(R"({"id": 999999, "method": "session.list", "params": {}})" "\n");
  c.waitFor({"\"id\":999999"});
  return 0;
}
