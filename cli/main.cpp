// Entry point of the `faep` CLI: collects the registered subcommands and runs one.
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
  for (auto& [name, setup] : faep::cli::registry()) setup(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const faep::cli::CommandError& e) {
    std::cerr << "faep: " << e.what() << "\n";
    return e.exit_code;
  } catch (const std::exception& e) {
    std::cerr << "faep: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
