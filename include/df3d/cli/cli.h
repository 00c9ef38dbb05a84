// The df3d command line: one function per subcommand, dispatched by Main.
#pragma once

#include <ostream>

namespace df3d::cli {

// Runs df3d on `argv` (argv[0] is the program name) and returns its exit code: 0 on success,
// 2 for bad input or usage (the message names the file, camera, frame or key), 1 for an
// internal error. Results go to `out`, messages to `err` and the log.
int Main(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace df3d::cli
