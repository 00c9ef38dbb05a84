// Errors that df3d reports to its user.
//
// Three tiers, as in COLMAP: an InputError is the user's to fix (a malformed file, a missing
// camera, a bad option) and makes `df3d` exit with code 2; any other exception is an internal
// error (exit code 1); violated internal invariants use DF3D_CHECK.
#pragma once

#include <fmt/core.h>

#include <stdexcept>
#include <string>

namespace df3d {

// Exit codes of the df3d executable.
inline constexpr int kExitOk = 0;
inline constexpr int kExitInternalError = 1;
inline constexpr int kExitInputError = 2;

// Bad input: the message names the file, camera, frame, line or key and what was expected.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// Throws an InputError with a fmt-formatted message.
template <typename... Args>
[[noreturn]] void ThrowInputError(fmt::format_string<Args...> format, Args&&... args) {
  throw InputError(fmt::format(format, std::forward<Args>(args)...));
}

// An internal invariant that does not hold: a bug in df3d, not in its input.
class InternalError : public std::logic_error {
 public:
  explicit InternalError(const std::string& message) : std::logic_error(message) {}
};

}  // namespace df3d

#define DF3D_CHECK(condition)                                                                                \
  do {                                                                                                       \
    if (!(condition)) {                                                                                      \
      throw ::df3d::InternalError(::fmt::format("{}:{}: check failed: {}", __FILE__, __LINE__, #condition)); \
    }                                                                                                        \
  } while (false)
