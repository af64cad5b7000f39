// Test helpers that speak faep/1 on the wire: `faep serve` as a child process (loopback, port 0,
// stopped by PID) and a raw TCP connection that sends bytes and reads lines (skipping
// attachments), with a receive timeout so that no test can hang on a silent server.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

namespace faep::testing {

using json = nlohmann::json;

// `faep serve --listen 127.0.0.1:0 EXTRA` (env: assignments put before the command); the port
// comes from its first stdout line.
class ServerProcess {
 public:
  explicit ServerProcess(const std::string& extra, const std::string& env = "") {
    int fds[2];
    if (pipe(fds) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(fds[1], 1);
      close(fds[0]);
      const std::string cmd = env + " exec " + std::string(FAEP_BIN_DIR) + "/faep serve --listen 127.0.0.1:0 " + extra;
      execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    close(fds[1]);
    out_ = fdopen(fds[0], "r");
    char line[256] = {0};
    if (out_ && fgets(line, sizeof line, out_)) {
      const std::string s(line);
      if (s.rfind("listening", 0) == 0) port_ = static_cast<uint16_t>(std::stoi(s.substr(s.rfind(':') + 1)));
    }
  }
  ~ServerProcess() { stop(); }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;
  // SIGTERM, then up to 10 s for the exit; SIGKILL after that (status -9). Exit status otherwise.
  int stop() {
    if (pid_ <= 0) return status_;
    kill(pid_, SIGTERM);
    int st = 0;
    for (int i = 0; i < 200; ++i) {
      if (waitpid(pid_, &st, WNOHANG) == pid_) {
        pid_ = 0;
        if (out_) fclose(out_);
        out_ = nullptr;
        return status_ = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, &st, 0);
    pid_ = 0;
    if (out_) fclose(out_);
    out_ = nullptr;
    return status_ = -9;
  }
  bool alive() const { return pid_ > 0 && kill(pid_, 0) == 0 && waitpid(pid_, nullptr, WNOHANG) == 0; }
  uint16_t port() const { return port_; }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  uint16_t port_ = 0;
  FILE* out_ = nullptr;
  int status_ = -1;
};

// A raw TCP connection. Every receive gives up after timeout_s (then next() returns false).
class Raw {
 public:
  explicit Raw(uint16_t port, double timeout_s = 30.0) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    timeval tv{};
    tv.tv_sec = static_cast<time_t>(timeout_s);
    tv.tv_usec = static_cast<suseconds_t>((timeout_s - static_cast<double>(tv.tv_sec)) * 1e6);
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      close(fd_);
      fd_ = -1;
    }
  }
  ~Raw() { closeNow(); }
  Raw(const Raw&) = delete;
  Raw& operator=(const Raw&) = delete;
  void closeNow() {
    if (fd_ >= 0) close(fd_);
    fd_ = -1;
  }
  bool ok() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  bool send(const std::string& bytes) {
    size_t off = 0;
    while (off < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL);
      if (n <= 0) return false;
      off += static_cast<size_t>(n);
    }
    return true;
  }
  // Next JSON line; false on EOF, error or timeout.
  bool next(json* out) {
    for (;;) {
      const size_t nl = buf_.find('\n');
      if (nl != std::string::npos) {
        const std::string line = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        if (line.empty()) continue;
        *out = json::parse(line, nullptr, false);
        if (out->is_object() && out->contains("attachment_bytes")) {
          const size_t n = (*out)["attachment_bytes"].get<size_t>();
          while (buf_.size() < n && fill()) {
          }
          buf_.erase(0, std::min(n, buf_.size()));
        }
        return true;
      }
      if (!fill()) return false;
    }
  }
  // Sends a request and returns the reply with that id; the lines before it go to *before.
  json call(const std::string& line_without_newline, const json& id, std::vector<json>* before = nullptr) {
    if (!send(line_without_newline + "\n")) return json();
    json m;
    while (next(&m)) {
      if (m.is_object() && m.contains("id") && m["id"] == id && (m.contains("result") || m.contains("error"))) return m;
      if (before) before->push_back(m);
    }
    return json();
  }
  // Reads the server's hello, then sends the client's (with token when given); returns the reply.
  json hello(const std::string& token = "") {
    json m;
    if (!next(&m)) return json();
    json p = {{"protocol", "faep/1"}, {"client", "wire-test"}};
    if (!token.empty()) p["token"] = token;
    return call(json{{"id", "hello"}, {"method", "hello"}, {"params", p}}.dump(), "hello");
  }

 private:
  bool fill() {
    char b[65536];
    const ssize_t n = recv(fd_, b, sizeof b, 0);
    if (n <= 0) return false;
    buf_.append(b, static_cast<size_t>(n));
    return true;
  }
  int fd_ = -1;
  std::string buf_;
};

inline std::string req(const json& id, const std::string& method, const json& params) {
  return json{{"id", id}, {"method", method}, {"params", params}}.dump();
}
inline std::string withAttachment(const json& id, const std::string& method, const json& params, const std::string& att) {
  return json{{"id", id}, {"method", method}, {"params", params}, {"attachment_bytes", att.size()}}.dump() + "\n" + att;
}

}  // namespace faep::testing
