// `faep serve --log-format json` from its documented interface: every stderr line is a JSON object
// with ts, level, event; a sim-vehicle exploration of the maze logs connection.accepted,
// session.created, session.finished (termination and figures), session.closed, connection.closed
// (errors by class) and server.stopped; info level has no per-message lines; a connection over
// --max-connections is logged as connection.refused with its reason.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;
const std::string kBin = FAEP_BIN_DIR;

// Runs cmd (sh -c) with stdout on a pipe; returns the PID.
pid_t spawn(const std::string& cmd, int* stdout_fd) {
  int fds[2];
  if (stdout_fd && pipe(fds) != 0) return -1;
  const pid_t pid = fork();
  if (pid == 0) {
    if (stdout_fd) {
      dup2(fds[1], 1);
      close(fds[0]);
    }
    execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  if (stdout_fd) {
    close(fds[1]);
    *stdout_fd = fds[0];
  }
  return pid;
}

// Starts faep serve on a loopback ephemeral port, stderr to log; returns the port (0 on failure).
uint16_t startServer(const std::string& args, const fs::path& log, pid_t* pid, FILE** out) {
  int fd = -1;
  *pid = spawn(kBin + "/faep serve --listen 127.0.0.1:0 " + args + " 2> " + log.string(), &fd);
  *out = fdopen(fd, "r");
  char line[256] = {0};
  if (!*out || !fgets(line, sizeof line, *out)) return 0;
  const std::string s(line);
  return static_cast<uint16_t>(std::stoi(s.substr(s.rfind(':') + 1)));
}

int stopServer(pid_t pid, FILE* out) {
  kill(pid, SIGTERM);
  int st = 0;
  waitpid(pid, &st, 0);
  fclose(out);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Every line of the log, parsed; a line that is not a JSON object with ts/level/event fails.
std::vector<json> readLog(const fs::path& p) {
  std::vector<json> lines;
  std::istringstream in(slurp(p));
  std::string line;
  while (std::getline(in, line)) {
    const json j = json::parse(line, nullptr, false);
    EXPECT_TRUE(j.is_object()) << "not a JSON object: " << line;
    if (!j.is_object()) continue;
    EXPECT_TRUE(j.contains("ts") && j.contains("level") && j.contains("event")) << line;
    lines.push_back(j);
  }
  return lines;
}

std::vector<json> events(const std::vector<json>& log, const std::string& name) {
  std::vector<json> out;
  for (const auto& j : log)
    if (j.value("event", "") == name) out.push_back(j);
  return out;
}

int connectLoopback(uint16_t port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

TEST(ServerLog, JsonLinesNameEverySessionEvent) {
  const fs::path dir = fs::temp_directory_path() / ("faep_server_log_test_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  pid_t server = -1;
  FILE* out = nullptr;
  const uint16_t port = startServer("--log-format json", dir / "server.log", &server, &out);
  ASSERT_GT(port, 0);
  const pid_t vehicle = spawn(kBin + "/faep sim-vehicle --connect 127.0.0.1:" + std::to_string(port) +
                                  " --scene maze --planner classic --seed 1 --compute-time zero --out " + (dir / "run").string() +
                                  " > " + (dir / "vehicle.log").string() + " 2>&1",
                              nullptr);
  ASSERT_GT(vehicle, 0);
  int st = 0;
  ASSERT_EQ(waitpid(vehicle, &st, 0), vehicle);
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << slurp(dir / "vehicle.log");
  const json report = json::parse(slurp(dir / "run" / "report.json"));
  // The connection.closed line is written when the server sees the client go: wait for it (bounded).
  for (int i = 0; i < 100 && slurp(dir / "server.log").find("connection.closed") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(stopServer(server, out), 0);

  const std::vector<json> log = readLog(dir / "server.log");
  ASSERT_EQ(events(log, "server.started").size(), 1u) << slurp(dir / "server.log");
  EXPECT_EQ(events(log, "server.started")[0]["port"], port);
  const auto accepted = events(log, "connection.accepted");
  ASSERT_EQ(accepted.size(), 1u);
  EXPECT_EQ(accepted[0]["level"], "info");
  EXPECT_EQ(accepted[0]["peer"].get<std::string>().rfind("127.0.0.1:", 0), 0u);
  const auto created = events(log, "session.created");
  ASSERT_EQ(created.size(), 1u);
  const std::string sid = created[0]["session"];
  EXPECT_EQ(sid.size(), 32u) << "a 128-bit random id in hex";
  EXPECT_EQ(created[0]["mode"], "lockstep");
  EXPECT_EQ(created[0]["planner"], "classic");
  EXPECT_EQ(created[0]["connection"], accepted[0]["connection"]);
  const auto finished = events(log, "session.finished");
  ASSERT_EQ(finished.size(), 1u);
  EXPECT_EQ(finished[0]["session"], sid);
  EXPECT_EQ(finished[0]["termination"], report["termination"]);
  EXPECT_EQ(finished[0]["frames"], report["frames_integrated"]);
  EXPECT_GT(finished[0]["explored_volume_m3"].get<double>(), 0.0);
  EXPECT_GT(finished[0]["replans"].get<int>(), 0);
  const auto closed = events(log, "session.closed");
  ASSERT_EQ(closed.size(), 1u);
  EXPECT_EQ(closed[0]["session"], sid);
  EXPECT_EQ(closed[0]["state"], "finished");
  EXPECT_FALSE(closed[0]["reason"].get<std::string>().empty());
  const auto conn_closed = events(log, "connection.closed");
  ASSERT_EQ(conn_closed.size(), 1u);
  EXPECT_TRUE(conn_closed[0]["errors"].is_object());
  EXPECT_GT(conn_closed[0]["messages"].get<int>(), report["frames_integrated"].get<int>());
  const auto stopped = events(log, "server.stopped");
  ASSERT_EQ(stopped.size(), 1u);
  EXPECT_TRUE(stopped[0]["errors"].is_object());
  // Info level: a handful of lines for hundreds of frames, none per message.
  EXPECT_TRUE(events(log, "message").empty());
  EXPECT_LT(log.size(), 20u) << slurp(dir / "server.log");
  fs::remove_all(dir);
}

TEST(ServerLog, OverTheConnectionLimitIsRefusedWithItsReason) {
  const fs::path dir = fs::temp_directory_path() / ("faep_server_log_refused_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  pid_t server = -1;
  FILE* out = nullptr;
  const uint16_t port = startServer("--log-format json --log-level debug --max-connections 1", dir / "server.log", &server, &out);
  ASSERT_GT(port, 0);
  const int first = connectLoopback(port);
  ASSERT_GE(first, 0);
  // The first connection's hello arrives once it is accepted; then a second one is over the limit.
  char buf[4096];
  ASSERT_GT(recv(first, buf, sizeof buf, 0), 0);
  const int second = connectLoopback(port);
  ASSERT_GE(second, 0);
  ASSERT_GT(recv(second, buf, sizeof buf, 0), 0);  // its final connection_limit error
  const std::string bad = "{\"id\":1,\"method\":\"no.such\"}\n";
  ASSERT_EQ(send(first, bad.data(), bad.size(), 0), static_cast<ssize_t>(bad.size()));
  ASSERT_GT(recv(first, buf, sizeof buf, 0), 0);  // the method_not_found error
  close(first);
  close(second);
  for (int i = 0; i < 100 && slurp(dir / "server.log").find("connection.closed") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(stopServer(server, out), 0);
  const std::vector<json> log = readLog(dir / "server.log");
  const auto refused = events(log, "connection.refused");
  ASSERT_EQ(refused.size(), 1u) << slurp(dir / "server.log");
  EXPECT_EQ(refused[0]["reason"], "connection_limit");
  EXPECT_EQ(refused[0]["max_connections"], 1);
  const auto closed = events(log, "connection.closed");
  ASSERT_EQ(closed.size(), 1u) << slurp(dir / "server.log");
  EXPECT_EQ(closed[0]["reason"], "client closed");
  EXPECT_EQ(closed[0]["errors"]["method_not_found"], 1);
  // Debug level: the message line.
  const auto messages = events(log, "message");
  ASSERT_EQ(messages.size(), 1u);
  EXPECT_EQ(messages[0]["method"], "no.such");
  EXPECT_EQ(events(log, "server.stopped")[0]["errors"]["method_not_found"], 1);
  fs::remove_all(dir);
}

TEST(ServerLog, UnknownLevelOrFormatIsAUsageError) {
  EXPECT_EQ(WEXITSTATUS(std::system((kBin + "/faep serve --log-level verbose 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((kBin + "/faep serve --log-format xml 2>/dev/null").c_str())), 2);
}

}  // namespace
