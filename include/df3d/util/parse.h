// Strict parsing of numbers from text: the whole field must be a number.
#pragma once

#include <optional>
#include <string_view>

namespace df3d {

// Parses a decimal integer; nullopt unless the whole of `text` is one.
std::optional<long long> ParseInt(std::string_view text);

// Parses a floating-point number ("nan", "NaN", "inf" accepted); nullopt unless the whole of
// `text` is one. Leading and trailing spaces are ignored.
std::optional<double> ParseDouble(std::string_view text);

// True if `text` is one of the spellings of a missing value in CSV files written by pandas,
// numpy or df3d: empty, "nan", "NaN", "NAN", "-nan".
bool IsMissingValue(std::string_view text);

// `text` without leading and trailing spaces, tabs and carriage returns.
std::string_view Trim(std::string_view text);

}  // namespace df3d
