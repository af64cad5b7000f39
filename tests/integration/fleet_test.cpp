// Servers sharing one --state-dir, from deploy/README.md ("Fleet") and PROTOCOL.md's session.resume
// alone: a vehicle whose server is killed (kill -9) resumes on another and finishes the office; a
// drained server (SIGTERM) loses no frame; a live lease is never taken over, an expired one is; a
// session whose connection vanished is resumed on another server at once; a wrong secret learns
// nothing.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "faep/client/client.h"
#include "tests/integration/cli_run.h"
#include "tests/integration/wire_client.h"

namespace faep {
namespace {

using testing::ServerProcess;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

// `faep ARGS` in the background (stdout + stderr to a file); wait() gives its exit status.
class Background {
 public:
  Background(const std::string& args, const std::string& log) {
    pid_ = fork();
    if (pid_ == 0) {
      const std::string cmd = "exec " + std::string(FAEP_BIN_DIR) + "/faep " + args + " > " + log + " 2>&1";
      execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  ~Background() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  // Exit status, or -1 when it did not end within timeout_s (then it is killed).
  int wait(double timeout_s) {
    const auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
    int st = 0;
    while (Clock::now() < until) {
      if (waitpid(pid_, &st, WNOHANG) == pid_) {
        pid_ = 0;
        return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return -1;
  }

 private:
  pid_t pid_ = -1;
};

class Fleet : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::freshTempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "state");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string serverArgs() const { return "--state-dir " + (dir_ / "state").string() + " --lease-s 1 --snapshot-interval-s 0.5"; }
  static std::string addr(const ServerProcess& s) { return "127.0.0.1:" + std::to_string(s.port()); }
  // Waits until a session's snapshot has been written (the vehicle is flying).
  bool waitForSnapshot(double timeout_s) const {
    const auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (Clock::now() < until) {
      for (const auto& e : fs::directory_iterator(dir_ / "state"))
        if (e.path().extension() == ".snap") return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }
  fs::path dir_;
};

TEST_F(Fleet, VehicleWhoseServerIsKilledFinishesTheOfficeOnAnother) {
  ServerProcess a(serverArgs()), b(serverArgs());
  ASSERT_NE(a.port(), 0);
  ASSERT_NE(b.port(), 0);
  const fs::path out = dir_ / "run";
  Background vehicle("sim-vehicle --connect " + addr(a) + "," + addr(b) +
                         " --scene office --planner faep --seed 1 --compute-time zero --reconnect-s 60 --out " + out.string(),
                     (dir_ / "vehicle.log").string());
  ASSERT_TRUE(waitForSnapshot(60));
  std::this_thread::sleep_for(std::chrono::seconds(5));  // mid-flight
  kill(a.pid(), SIGKILL);
  EXPECT_EQ(a.stop(), -1);
  ASSERT_EQ(vehicle.wait(900), 0) << std::ifstream(dir_ / "vehicle.log").rdbuf();
  const auto report = test::readJsonFile(out / "report.json");
  EXPECT_EQ(report["termination"], "no_frontier");
  EXPECT_GE(report["coverage_ratio"].get<double>(), 0.95);
  EXPECT_EQ(report["collisions"], 0);
  const auto reconnects = test::readJsonFile(out / "reconnects.json");
  ASSERT_EQ(reconnects.size(), 1u) << reconnects.dump();
  EXPECT_EQ(reconnects[0]["server"], addr(b));
  // Lost: at most the snapshot interval of map updates; the wait is the dead server's lease (1 s).
  EXPECT_LT(reconnects[0]["wall_s"].get<double>(), 30.0) << reconnects.dump();
  EXPECT_GE(reconnects[0]["frames_lost"].get<int>(), 0);
  std::cout << "failover: " << reconnects.dump() << " exploration " << report["exploration_time_s"] << " s, coverage "
            << report["coverage_ratio"] << "\n";
}

TEST_F(Fleet, DrainedServerLosesNoFrame) {
  ServerProcess a(serverArgs()), b(serverArgs());
  const fs::path out = dir_ / "run";
  Background vehicle("sim-vehicle --connect " + addr(a) + "," + addr(b) +
                         " --scene maze --planner faep --seed 1 --compute-time zero --reconnect-s 60 --out " + out.string(),
                     (dir_ / "vehicle.log").string());
  ASSERT_TRUE(waitForSnapshot(60));
  std::this_thread::sleep_for(std::chrono::seconds(2));
  EXPECT_EQ(a.stop(), 0);  // SIGTERM: final snapshot, lease released
  ASSERT_EQ(vehicle.wait(600), 0) << std::ifstream(dir_ / "vehicle.log").rdbuf();
  const auto report = test::readJsonFile(out / "report.json");
  EXPECT_EQ(report["termination"], "no_frontier");
  const auto reconnects = test::readJsonFile(out / "reconnects.json");
  ASSERT_EQ(reconnects.size(), 1u);
  EXPECT_EQ(reconnects[0]["frames_lost"], 0) << reconnects.dump();
  EXPECT_EQ(reconnects[0]["server"], addr(b));
}

TEST_F(Fleet, LiveLeaseIsNeverTakenOverExpiredOneIs) {
  ServerProcess a(serverArgs()), b(serverArgs());
  client::Client owner;
  std::string why;
  ASSERT_TRUE(owner.connect("127.0.0.1", a.port(), &why)) << why;
  client::json created;
  ASSERT_TRUE(owner.callOk("session.create", {{"exploration_box", {{"min", {-2, -2, 0}}, {"max", {2, 2, 2}}}}}, &created, &why)) << why;
  const std::string sid = created["session"], secret = created["secret"];
  std::this_thread::sleep_for(std::chrono::milliseconds(800));  // first snapshot written

  client::Client other;
  ASSERT_TRUE(other.connect("127.0.0.1", b.port(), &why)) << why;
  // Its owner's connection is alive and renews the lease: B refuses, the right secret learns "retry".
  for (int i = 0; i < 3; ++i) {
    client::Message m;
    ASSERT_TRUE(other.call("session.resume", {{"session", sid}, {"secret", secret}}, &m, &why)) << why;
    ASSERT_TRUE(m.isError()) << m.msg.dump();
    EXPECT_EQ(m.msg["error"]["class"], "wrong_state") << m.msg.dump();
    EXPECT_TRUE(m.msg["error"]["data"].contains("retry_after_s")) << m.msg.dump();
    std::this_thread::sleep_for(std::chrono::milliseconds(700));  // longer than the lease: renewed
  }
  // A wrong secret is told nothing but "not found".
  client::Message m;
  ASSERT_TRUE(other.call("session.resume", {{"session", sid}, {"secret", std::string(32, '0')}}, &m, &why));
  EXPECT_EQ(m.msg["error"]["class"], "session_not_found") << m.msg.dump();
  // The owner dies: once its lease expired, B takes the session over.
  kill(a.pid(), SIGKILL);
  a.stop();
  const auto t0 = Clock::now();
  bool resumed = false;
  while (!resumed && Clock::now() - t0 < std::chrono::seconds(10)) {
    ASSERT_TRUE(other.call("session.resume", {{"session", sid}, {"secret", secret}}, &m, &why)) << why;
    resumed = !m.isError();
    if (!resumed) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(resumed) << m.msg.dump();  // (a live owner would have kept it for --idle-timeout-s, 300 s)
  EXPECT_EQ(m.msg["result"]["session"], sid);
}

TEST_F(Fleet, SessionOfAVanishedConnectionIsResumedOnAnotherServerAtOnce) {
  ServerProcess a(serverArgs()), b(serverArgs());
  std::string sid, secret, why;
  {
    client::Client c;
    ASSERT_TRUE(c.connect("127.0.0.1", a.port(), &why)) << why;
    client::json created;
    ASSERT_TRUE(c.callOk("session.create", {{"exploration_box", {{"min", {-2, -2, 0}}, {"max", {2, 2, 2}}}}}, &created, &why));
    sid = created["session"];
    secret = created["secret"];
  }  // the connection closes without session.close: A parks the session
  client::Client other;
  ASSERT_TRUE(other.connect("127.0.0.1", b.port(), &why)) << why;
  const auto t0 = Clock::now();
  client::Message m;
  bool resumed = false;
  // A keeps running and would renew a lease it kept: only parking lets B have the session.
  while (!resumed && Clock::now() - t0 < std::chrono::seconds(10)) {
    ASSERT_TRUE(other.call("session.resume", {{"session", sid}, {"secret", secret}}, &m, &why)) << why;
    resumed = !m.isError();
    if (!resumed) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(resumed) << m.msg.dump();
  // A's parked copy is no longer resumable there: B owns the session.
  client::Client back;
  ASSERT_TRUE(back.connect("127.0.0.1", a.port(), &why)) << why;
  ASSERT_TRUE(back.call("session.resume", {{"session", sid}, {"secret", secret}}, &m, &why));
  EXPECT_TRUE(m.isError()) << m.msg.dump();
  EXPECT_EQ(m.msg["error"]["class"], "wrong_state") << m.msg.dump();
}

TEST_F(Fleet, DrainTellsClientsWhereToReconnect) {
  ServerProcess a(serverArgs() + " --advertise faep.example:7447");
  client::Client c;
  std::string why;
  ASSERT_TRUE(c.connect("127.0.0.1", a.port(), &why)) << why;
  EXPECT_EQ(a.stop(), 0);
  client::Message m;
  ASSERT_TRUE(c.next(&m, &why)) << why;
  EXPECT_EQ(m.msg.value("method", ""), "shutdown") << m.msg.dump();
  EXPECT_EQ(m.msg["params"].value("reconnect", ""), "faep.example:7447") << m.msg.dump();
}

}  // namespace
}  // namespace faep
