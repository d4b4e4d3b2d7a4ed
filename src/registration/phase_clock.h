#pragma once
// Milliseconds between laps: the profile's phases, timed back to back.
#include <chrono>

namespace fpps {

class PhaseClock {
 public:
  // Milliseconds since the last lap (or construction), and a new lap starts.
  double lap() {
    const auto now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - last_).count();
    last_ = now;
    return ms;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

}  // namespace fpps
