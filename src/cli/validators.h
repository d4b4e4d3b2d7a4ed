#pragma once
// Numeric flag checks whose messages a person can read ("must be > 0"),
// where CLI11's own print the whole range down to DBL_MAX's 309 digits.
#include <CLI/CLI.hpp>
#include <string>

namespace fpps::cli {

inline CLI::Validator numberAbove(double bound, bool inclusive) {
  const std::string rule = std::string(inclusive ? ">= " : "> ") + (bound == 0 ? "0" : std::to_string(bound));
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double v = 0;
        std::size_t used = 0;
        try {
          v = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != text.size() || text.empty()) return "'" + text + "' is not a number";
        return (inclusive ? v >= bound : v > bound) ? "" : "must be " + rule + " (got " + text + ")";
      },
      rule);
}

inline const CLI::Validator Positive = numberAbove(0, false);
inline const CLI::Validator NonNegative = numberAbove(0, true);

}  // namespace fpps::cli
