// Subcommand registry of the `faep` CLI: each cmd_*.cpp registers itself with FAEP_COMMAND.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace faep::cli {

// Exit status of every subcommand (README "Exit status").
constexpr int kExitOk = 0;       // the command did its work (an exploration: whatever its termination)
constexpr int kExitFailure = 1;  // it could not: connection, server or replay failure, internal error
constexpr int kExitUsage = 2;    // bad input: command line, a value out of range, a file it names

// Adds a subcommand to the app. The callback set on the subcommand runs it; it throws
// CommandError for a clean non-zero exit with a message.
using CommandSetup = std::function<void(CLI::App& app)>;
bool registerCommand(const std::string& name, CommandSetup setup);

struct CommandError : std::runtime_error {
  explicit CommandError(const std::string& what, int code = kExitUsage) : std::runtime_error(what), exit_code(code) {}
  int exit_code;
};

}  // namespace faep::cli

#define FAEP_COMMAND(name, fn) \
  static const bool faep_command_registered_##name = ::faep::cli::registerCommand(#name, fn)
