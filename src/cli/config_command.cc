// df3d config: print the effective configuration (defaults <- --config <- --set).
#include "commands.h"
#include "df3d/util/error.h"

namespace df3d::cli {

Command AddConfigCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  CLI::App* command = app.add_subcommand(
      "config", "Print the effective configuration: the defaults, then --config files, then --set");
  return {command, [&global, &out] {
            out << MakeConfig(global).ToToml();
            return kExitOk;
          }};
}

}  // namespace df3d::cli
