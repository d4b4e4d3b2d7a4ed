#pragma once
// A progress bar on a terminal (frames done, frames/s, ETA); silent otherwise.
#include <unistd.h>

#include <chrono>
#include <cstdio>

namespace fpps::cli {

class ProgressBar {
 public:
  explicit ProgressBar(const char* what) : what_(what), on_(::isatty(STDERR_FILENO)) {}
  void update(std::size_t done, std::size_t total) {
    if (!on_) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double rate = s > 0 ? double(done) / s : 0, eta = rate > 0 ? double(total - done) / rate : 0;
    const int width = 30, fill = total ? int(width * done / total) : width;
    std::fprintf(stderr, "\r%s [%.*s%*s] %zu/%zu  %.1f frames/s  ETA %.0f s ", what_, fill,
                 "##############################", width - fill, "", done, total, rate, eta);
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  const char* what_;
  bool on_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace fpps::cli
