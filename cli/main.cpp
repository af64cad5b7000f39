// Entry point of the `faep` CLI: collects the registered subcommands and runs one. Exit status
// (README "Exit status"): 0 success, 2 bad input or usage (parse errors included), 1 failure.
#include <iostream>
#include <map>

#include "commands.h"

namespace faep::cli {

static std::map<std::string, CommandSetup>& registry() {
  static std::map<std::string, CommandSetup> r;
  return r;
}

bool registerCommand(const std::string& name, CommandSetup setup) {
  registry()[name] = std::move(setup);
  return true;
}

}  // namespace faep::cli

int main(int argc, char** argv) {
  CLI::App app{"faep: fast autonomous exploration planner (FAEP on FUEL)"};
  app.set_version_flag("--version", std::string(FAEP_VERSION));
  app.require_subcommand(1);
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return "faep: " + std::string(e.what()) + "\nRun with --help for more information.\n";
  });
  for (auto& [name, setup] : faep::cli::registry()) setup(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every other parse error (CLI11's own codes 100-1xx) is usage.
    return app.exit(e) == 0 ? faep::cli::kExitOk : faep::cli::kExitUsage;
  } catch (const faep::cli::CommandError& e) {
    std::cerr << "faep: " << e.what() << "\n";
    return e.exit_code;
  } catch (const std::exception& e) {
    std::cerr << "faep: internal error: " << e.what() << "\n";
    return faep::cli::kExitFailure;
  }
  return faep::cli::kExitOk;
}
