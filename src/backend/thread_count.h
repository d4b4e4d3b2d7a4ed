#pragma once
// The threads a CPU loop runs on: those asked for, or every core (0).
#include <algorithm>
#include <thread>

namespace fpps {

inline int threadCount(int requested) {
  return requested > 0 ? requested : int(std::max(1u, std::thread::hardware_concurrency()));
}

}  // namespace fpps
