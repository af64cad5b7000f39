// The README's exit-status table, checked on build/bin/faep as a user runs it: for every subcommand
// an unknown flag, a missing argument and a bad value exit 2 (the message naming flag, value and
// range), a run that works exits 0, a failure of the run itself (nothing listening, port taken,
// replay mismatch) exits 1.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace {

namespace fs = std::filesystem;
const std::string kFaep = std::string(FAEP_BIN_DIR) + "/faep";
const std::string kData = FAEP_TEST_DATA_DIR;

struct Run {
  int code = -1;
  std::string output;  // stdout and stderr
};

Run faep(const std::string& args) {
  Run r;
  FILE* p = popen((kFaep + " " + args + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  size_t got;
  while ((got = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), got);
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// Expects exit code `code` and every one of `says` in the output.
void expectExit(const std::string& args, int code, std::initializer_list<const char*> says = {}) {
  const Run r = faep(args);
  EXPECT_EQ(r.code, code) << "faep " << args << "\n" << r.output;
  for (const char* s : says) EXPECT_NE(r.output.find(s), std::string::npos) << "faep " << args << ": no '" << s << "' in\n" << r.output;
}

// `faep serve --listen 127.0.0.1:PORT` in the background (exec, no shell); port() from its first line.
class Serve {
 public:
  explicit Serve(int port = 0) {
    int fds[2];
    if (pipe(fds) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(fds[1], 1);
      close(fds[0]);
      const std::string listen = "127.0.0.1:" + std::to_string(port);
      execl(kFaep.c_str(), "faep", "serve", "--listen", listen.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    close(fds[1]);
    out_ = fdopen(fds[0], "r");
    char line[128] = {0};
    if (out_ && fgets(line, sizeof line, out_) && std::string(line).rfind("listening ", 0) == 0)
      port_ = std::stoi(std::string(line).substr(std::string(line).rfind(':') + 1));
  }
  ~Serve() { stop(); }
  // SIGTERM, then the exit code.
  int stop() {
    if (pid_ <= 0) return code_;
    kill(pid_, SIGTERM);
    int st = 0;
    waitpid(pid_, &st, 0);
    pid_ = 0;
    if (out_) fclose(out_);
    out_ = nullptr;
    return code_ = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }
  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }

 private:
  pid_t pid_ = -1;
  FILE* out_ = nullptr;
  int port_ = 0;
  int code_ = -1;
};

class ExitStatus : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("faep-exit-" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string tmp(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(ExitStatus, TopLevel) {
  expectExit("", 2, {"subcommand"});
  expectExit("teleport", 2, {"subcommand"});
  expectExit("--bogus", 2, {"subcommand"});
  expectExit("config --dump --bogus", 2, {"--bogus"});
  expectExit("--version", 0);
  expectExit("--help", 0, {"explore", "scene-export"});
}

TEST_F(ExitStatus, Explore) {
  expectExit("explore --bogus", 2, {"--bogus"});
  expectExit("explore --scene", 2, {"--scene"});
  expectExit("explore --seed -1", 2, {"--seed", "-1", "[0, 2147483647]"});
  expectExit("explore --seed 2147483648", 2, {"--seed", "2147483648", "[0, 2147483647]"});
  expectExit("explore --seed 1x", 2, {"--seed", "'1x' is not an integer"});
  expectExit("explore --time-limit-s 0", 2, {"--time-limit-s", "(0, 86400]"});
  expectExit("explore --time-limit-s nan", 2, {"--time-limit-s", "'nan' is not a finite number"});
  expectExit("explore --compute-time -1", 2, {"--compute-time", "[0, 10]"});
  expectExit("explore --scene atlantis --out " + tmp("x"), 2, {"atlantis"});
  expectExit("explore --planner magic --scene maze --out " + tmp("x"), 2, {"magic"});
  expectExit("explore --scene maze --planner classic --time-limit-s 3 --compute-time zero --out " + tmp("explore"), 0,
             {"time_limit after 3.0 s"});
}

TEST_F(ExitStatus, Config) {
  expectExit("config --bogus", 2, {"--bogus"});
  expectExit("config --config", 2, {"--config"});
  {
    std::ofstream(tmp("bad.json")) << R"({"limits": {"max_vel_mps": -1}})";
  }
  expectExit("config --config " + tmp("bad.json"), 2, {"max_vel_mps"});
  expectExit("config --config " + tmp("absent.json"), 2, {"absent.json"});
  expectExit("config --dump", 0, {"\"planner\""});
}

TEST_F(ExitStatus, Atsp) {
  const std::string br17 = kData + "/tsplib/br17.atsp";
  expectExit("atsp " + br17 + " --bogus", 2, {"--bogus"});
  expectExit("atsp", 2, {"file"});
  expectExit("atsp " + br17 + " --time-limit-ms -5", 2, {"--time-limit-ms", "-5", "[0, 600000]"});
  expectExit("atsp " + br17 + " --seed -1", 2, {"--seed", "-1"});
  expectExit("atsp " + br17 + " --max-iterations -3", 2, {"--max-iterations", "-3"});
  expectExit("atsp " + tmp("absent.atsp"), 2, {"absent.atsp"});
  expectExit("atsp " + br17, 0, {"\"cost\": 39"});
}

TEST_F(ExitStatus, Bench) {
  const std::string ok = " --planners classic --time-limit-s 3 --compute-time zero --out " + tmp("bench");
  expectExit("bench --bogus", 2, {"--bogus"});
  expectExit("bench --seeds", 2, {"--seeds"});
  expectExit("bench --seeds 0" + ok, 2, {"--seeds", "[1, 1000]"});
  expectExit("bench --jobs -2" + ok, 2, {"--jobs", "-2", "[1, 256]"});
  expectExit("bench --scenes atlantis --seeds 1" + ok, 2, {"atlantis"});
  expectExit("bench --scenes maze --planners magic --seeds 1", 2, {"magic"});
  expectExit("bench --scenes maze --seeds 1" + ok, 0, {"1 runs (0 reused, 0 failed)"});
}

TEST_F(ExitStatus, Serve) {
  expectExit("serve --bogus", 2, {"--bogus"});
  expectExit("serve --listen", 2, {"--listen"});
  expectExit("serve --listen 127.0.0.1:70000", 2, {"--listen", "70000", "[0, 65535]"});
  expectExit("serve --listen 127.0.0.1:80x", 2, {"--listen", "80x"});
  expectExit("serve --max-sessions 0", 2, {"--max-sessions", "[1, 100000]"});
  expectExit("serve --max-line-bytes -1", 2, {"--max-line-bytes", "-1"});
  expectExit("serve --idle-timeout-s -1", 2, {"--idle-timeout-s", "[0, 1000000]"});
  {
    std::ofstream(tmp("serve.toml")) << "max-sessions = -4\n";
  }
  expectExit("serve --config " + tmp("serve.toml"), 2, {"max-sessions", "-4"});
  Serve a;
  ASSERT_GT(a.port(), 0);
  expectExit("serve --listen " + a.address(), 1, {"127.0.0.1"});  // the port is taken: a failure, not usage
  EXPECT_EQ(a.stop(), 0);  // stopped by SIGTERM: success
}

TEST_F(ExitStatus, SimVehicle) {
  const std::string ok = " --scene maze --planner classic --time-limit-s 3 --compute-time zero --out " + tmp("sv");
  expectExit("sim-vehicle --bogus", 2, {"--bogus"});
  expectExit("sim-vehicle --connect", 2, {"--connect"});
  expectExit("sim-vehicle --seed -1", 2, {"--seed", "-1"});
  expectExit("sim-vehicle --mode fast", 2, {"--mode", "fast"});
  expectExit("sim-vehicle --reconnect-s -1", 2, {"--reconnect-s", "[0, 3600]"});
  expectExit("sim-vehicle --connect 127.0.0.1:0" + ok, 2, {"--connect", "[1, 65535]"});
  expectExit("sim-vehicle --planner magic --scene maze --out " + tmp("sv"), 2, {"--planner", "magic"});
  int free_port = 0;
  {
    Serve gone;  // a port that was just free: nothing listens there once it stopped
    free_port = gone.port();
  }
  ASSERT_GT(free_port, 0);
  expectExit("sim-vehicle --connect 127.0.0.1:" + std::to_string(free_port) + ok, 1);
  Serve s;
  ASSERT_GT(s.port(), 0);
  expectExit("sim-vehicle --connect " + s.address() + ok, 0, {"time_limit after 3.0 s"});
}

TEST_F(ExitStatus, Replay) {
  const std::string rec = kData + "/recordings/maze_4s.ndjson";
  expectExit("replay " + rec + " --bogus", 2, {"--bogus"});
  expectExit("replay", 2, {"file"});
  expectExit("replay " + rec + " --tolerance 2", 2, {"--tolerance", "[0, 1]"});
  expectExit("replay " + tmp("absent.ndjson"), 2, {"absent.ndjson"});
  expectExit("replay " + rec, 0, {"match"});
  // One recorded trajectory sample moved by 1 m: the replay must find the mismatch (exit 1).
  std::ifstream in(rec);
  std::ofstream out(tmp("tampered.ndjson"));
  std::string line;
  bool tampered = false;
  while (std::getline(in, line)) {
    nlohmann::json j = nlohmann::json::parse(line);
    if (!tampered && j.value("dir", "") == "out" && j["msg"].value("method", "") == "trajectory") {
      j["msg"]["params"]["samples"][0]["p"][0] = j["msg"]["params"]["samples"][0]["p"][0].get<double>() + 1.0;
      tampered = true;
    }
    out << j.dump() << "\n";
  }
  out.close();
  ASSERT_TRUE(tampered) << "the recording has no trajectory";
  expectExit("replay " + tmp("tampered.ndjson"), 1, {"MISMATCH"});
}

TEST_F(ExitStatus, SceneExport) {
  expectExit("scene-export --out " + tmp("m.gt") + " --bogus", 2, {"--bogus"});
  expectExit("scene-export --scene maze", 2, {"--out"});
  expectExit("scene-export --seed -1 --out " + tmp("m.gt"), 2, {"--seed", "-1"});
  expectExit("scene-export --scene atlantis --out " + tmp("m.gt"), 2, {"atlantis"});
  expectExit("scene-export --out " + tmp("nodir/m.gt"), 2, {"nodir"});
  expectExit("scene-export --scene maze --out " + tmp("m.gt"), 0, {"maze"});
  EXPECT_GT(fs::file_size(tmp("m.gt")), 1000u);
}

}  // namespace
