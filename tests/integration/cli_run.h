// Helpers of the CLI tests: run the faep executable, read JSON, make a fresh temporary folder.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace faep::test {

struct RunResult {
  int exit_code;
  std::string output;  // stdout + stderr
};

inline RunResult runFaep(const std::string& args) {
  const std::string cmd = std::string(FAEP_BIN_DIR) + "/faep " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

inline nlohmann::json readJsonFile(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

inline std::filesystem::path freshTempDir(const std::string& name) {
  std::filesystem::path d = std::filesystem::temp_directory_path() / ("faep_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}

}  // namespace faep::test
