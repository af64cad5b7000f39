// Crash-safe sessions: `faep serve --state-dir` is killed with SIGKILL in the middle of a maze
// exploration by `faep sim-vehicle --reconnect-s`, restarted on the same port with the same state
// dir; the vehicle reconnects, resumes its session and finishes the exploration.
#include <gtest/gtest.h>
#include <signal.h>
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

namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;
const std::string kBin = FAEP_BIN_DIR;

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

// Starts faep serve and returns its port (first stdout line), 0 on failure.
uint16_t startServer(const std::string& args, pid_t* pid, FILE** out) {
  int fd = -1;
  *pid = spawn(kBin + "/faep serve " + args, &fd);
  *out = fdopen(fd, "r");
  char line[256] = {0};
  if (!*out || !fgets(line, sizeof line, *out)) return 0;
  const std::string s(line);
  return static_cast<uint16_t>(std::stoi(s.substr(s.rfind(':') + 1)));
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(CrashRestore, KilledServerRestartsAndTheExplorationFinishes) {
  const fs::path dir = fs::temp_directory_path() / ("faep_crash_test_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "state");
  const std::string state = (dir / "state").string();
  pid_t server = -1;
  FILE* server_out = nullptr;
  const uint16_t port = startServer("--listen 127.0.0.1:0 --state-dir " + state + " --snapshot-interval-s 1", &server, &server_out);
  ASSERT_GT(port, 0);
  const std::string addr = "127.0.0.1:" + std::to_string(port);

  const pid_t vehicle = spawn(kBin + "/faep sim-vehicle --connect " + addr +
                                  " --scene maze --planner classic --seed 1 --compute-time zero --reconnect-s 120 --out " +
                                  (dir / "run").string() + " > " + (dir / "vehicle.log").string() + " 2>&1",
                              nullptr);
  ASSERT_GT(vehicle, 0);

  // Wait (bounded) until the session's snapshot holds a good part of the exploration (600 of the
  // maze's ~2400 frames), then kill the server without warning.
  // The session's id is random: its snapshot is the one session-*.snap in the state folder.
  auto snapFile = [&] {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir / "state", ec))
      if (e.path().extension() == ".snap") return e.path();
    return fs::path();
  };
  int frames_at_snapshot = 0;
  json h;
  int st = 0;
  for (int i = 0; i < 3000 && frames_at_snapshot < 600; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (waitpid(vehicle, &st, WNOHANG) == vehicle) FAIL() << "the vehicle ended before the crash: " << slurp(dir / "vehicle.log");
    const std::string content = slurp(snapFile());
    const size_t nl = content.find('\n');
    if (nl == std::string::npos) continue;
    h = json::parse(content.substr(0, nl), nullptr, false);
    if (h.is_object() && h.contains("policy")) frames_at_snapshot = h["policy"]["frames"].get<int>();
  }
  ASSERT_GE(frames_at_snapshot, 600) << "no snapshot appeared: " << slurp(dir / "vehicle.log");
  EXPECT_EQ(h["format"], "faep-session-snapshot/1");
  EXPECT_TRUE(h["exploring"].get<bool>());
  kill(server, SIGKILL);
  waitpid(server, &st, 0);
  fclose(server_out);

  // Restart on the same port with the same state dir.
  pid_t server2 = -1;
  FILE* out2 = nullptr;
  const uint16_t port2 = startServer("--listen " + addr + " --state-dir " + state, &server2, &out2);
  ASSERT_EQ(port2, port);

  ASSERT_EQ(waitpid(vehicle, &st, 0), vehicle);
  const std::string log = slurp(dir / "vehicle.log");
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << log;
  EXPECT_NE(log.find("1 reconnects"), std::string::npos) << log;
  const json report = json::parse(slurp(dir / "run" / "report.json"));
  EXPECT_EQ(report["termination"], "no_frontier") << log;
  EXPECT_GE(report["coverage_ratio"].get<double>(), 0.95) << log;
  EXPECT_EQ(report["collisions"].get<int>(), 0);
  std::printf("crash after >= %d frames in the snapshot; vehicle log:\n%s\n", frames_at_snapshot, log.c_str());

  kill(server2, SIGTERM);
  waitpid(server2, &st, 0);
  fclose(out2);
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  // The vehicle closed its session: no snapshot is left behind.
  EXPECT_TRUE(snapFile().empty()) << snapFile();
  fs::remove_all(dir);
}

}  // namespace
