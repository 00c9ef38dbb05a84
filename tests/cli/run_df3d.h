// The df3d command line called in-process, for the cli tests: exit code, output and errors.
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "df3d/cli/cli.h"

namespace df3d::testing {

struct Df3dResult {
  int code = -1;
  std::string out, err;
};

inline Df3dResult RunDf3d(std::vector<std::string> args) {
  args.insert(args.begin(), "df3d");
  std::vector<const char*> argv;
  for (const auto& arg : args) argv.push_back(arg.c_str());
  std::ostringstream out, err;
  Df3dResult result;
  result.code = cli::Main(static_cast<int>(argv.size()), argv.data(), out, err);
  result.out = out.str();
  result.err = err.str();
  return result;
}

inline bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace df3d::testing
