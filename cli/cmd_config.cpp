// `faep config --dump`: the whole default configuration (or with --config applied) as JSON.
#include <iostream>

#include "commands.h"
#include "faep/proto/config_json.h"
#include "run_setup.h"

namespace faep::cli {
namespace {

void setupConfig(CLI::App& app) {
  auto config_path = std::make_shared<std::string>();
  auto dump = std::make_shared<bool>(false);
  auto* sub = app.add_subcommand("config", "Print or check the configuration");
  sub->add_flag("--dump", *dump, "Print the whole configuration as JSON");
  sub->add_option("--config", *config_path, "Apply and validate this partial override first");
  sub->callback([config_path, dump] {
    const sim::RunConfig config = loadRunConfig(*config_path);
    if (*dump) {
      std::cout << proto::configToJson(config).dump(2) << "\n";
    } else {
      std::cout << "configuration is valid\n";
    }
  });
}

}  // namespace

FAEP_COMMAND(config, setupConfig);

}  // namespace faep::cli
