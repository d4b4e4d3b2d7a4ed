#pragma once
// The threads a CPU loop runs on: those asked for, or every core (0).
#include <algorithm>
#include <thread>

namespace fpps {

inline int threadCount(int requested) {
  // Read once: glibc reads /sys at every call, and a frame asks many times.
  static const int cores = int(std::max(1u, std::thread::hardware_concurrency()));
  return requested > 0 ? requested : cores;
}

}  // namespace fpps
