// `faep health` as deploy/k8s's probes use it, from its --help and deploy/README.md alone: exit 0
// and status "ok" for a live server, 1 with status "down" for a wrong token, no server or one that
// never answers, and with --ready 1 with status "full" while every session slot is taken.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "faep/client/client.h"
#include "tests/integration/cli_run.h"
#include "tests/integration/wire_client.h"

namespace faep {
namespace {

using testing::ServerProcess;

// The JSON verdict: the first output line that parses as an object.
nlohmann::json verdictOf(const std::string& output) {
  std::istringstream in(output);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] != '{') continue;
    return nlohmann::json::parse(line, nullptr, false);
  }
  return nullptr;
}

class HealthCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::freshTempDir("health");
    std::filesystem::create_directories(dir_);
    token_file_ = (dir_ / "token").string();
    std::ofstream(token_file_) << "s3cret-token\nignored second line\n";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string connect(uint16_t port) const { return "--connect 127.0.0.1:" + std::to_string(port); }

  std::filesystem::path dir_;
  std::string token_file_;
};

TEST_F(HealthCli, LiveServerIsHealthyAndReadyUntilItsSessionsAreTaken) {
  ServerProcess server("--token-file " + token_file_ + " --max-sessions 1");
  ASSERT_NE(server.port(), 0);
  auto r = test::runFaep("health " + connect(server.port()) + " --token-file " + token_file_ + " --ready");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  auto v = verdictOf(r.output);
  EXPECT_EQ(v.value("status", ""), "ok") << r.output;
  EXPECT_EQ(v.value("sessions", -1), 0);
  EXPECT_EQ(v.value("max_sessions", -1), 1);

  // Take the only slot: alive still, but not ready.
  client::Client c;
  std::string why;
  ASSERT_TRUE(c.connect("127.0.0.1", server.port(), &why, "s3cret-token")) << why;
  client::json created;
  ASSERT_TRUE(c.callOk("session.create", {{"exploration_box", {{"min", {-2, -2, 0}}, {"max", {2, 2, 2}}}}}, &created, &why)) << why;
  r = test::runFaep("health " + connect(server.port()) + " --token-file " + token_file_);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  r = test::runFaep("health " + connect(server.port()) + " --token-file " + token_file_ + " --ready");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(verdictOf(r.output).value("status", ""), "full") << r.output;
  EXPECT_NE(r.output.find("1 of 1 sessions in use"), std::string::npos) << r.output;
}

TEST_F(HealthCli, WrongTokenOrNoServerIsDown) {
  ServerProcess server("--token-file " + token_file_);
  ASSERT_NE(server.port(), 0);
  std::ofstream(dir_ / "wrong") << "not-the-token\n";
  auto r = test::runFaep("health " + connect(server.port()) + " --token-file " + (dir_ / "wrong").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(verdictOf(r.output).value("status", ""), "down") << r.output;
  EXPECT_NE(r.output.find("unauthorized"), std::string::npos) << r.output;
  const uint16_t port = server.port();
  server.stop();
  r = test::runFaep("health " + connect(port));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(verdictOf(r.output).value("status", ""), "down") << r.output;
}

TEST_F(HealthCli, ServerThatNeverAnswersFailsWithinTheTimeout) {
  // A listening socket nobody accepts on: the connection opens, the hello never comes.
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(listen(fd, 4), 0);
  socklen_t len = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  const auto r = test::runFaep("health " + connect(ntohs(addr.sin_port)) + " --timeout-s 0.5");
  close(fd);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("no answer"), std::string::npos) << r.output;
}

TEST_F(HealthCli, BadOptionsAreUsageErrors) {
  EXPECT_EQ(test::runFaep("health --connect nohostport").exit_code, 2);
  EXPECT_EQ(test::runFaep("health --timeout-s 0").exit_code, 2);
  EXPECT_EQ(test::runFaep("health --timeout-s nan").exit_code, 2);
  EXPECT_EQ(test::runFaep("health --token-file /nonexistent/token").exit_code, 2);
}

}  // namespace
}  // namespace faep
