// The message of the InputError that a call throws, for tests of how bad input is named.
#pragma once

#include <functional>
#include <string>

#include "df3d/util/error.h"

namespace df3d::testing {

// What `f` throws as InputError, or "(no error)".
inline std::string InputErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace df3d::testing
