#pragma once
// The statistics fpps bench reports.
#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace fpps::cli {

// The q-quantile by nearest rank (q = 0.5: median, 0.99: p99); for an even
// count the median is the mean of the middle two.
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) throw std::invalid_argument("fpps: quantile of no values");
  std::sort(v.begin(), v.end());
  if (q == 0.5 && v.size() % 2 == 0) return 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  const std::size_t rank = std::size_t(std::ceil(q * double(v.size())));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

// Fewer samples than this have no 99th percentile worth the name (it would be the maximum).
constexpr std::size_t kP99Samples = 100;

// v with `digits` decimals, for the tables ("0.000", not "-0.000", for what rounds to zero).
inline std::string fixed(double v, int digits) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << (std::abs(v) < 0.5 * std::pow(10.0, -digits) ? 0.0 : v);
  return s.str();
}

inline double mean(const std::vector<double>& v) {
  if (v.empty()) throw std::invalid_argument("fpps: mean of no values");
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}

// How many times faster than the baseline (baseline time / our time).
inline std::optional<double> speedup(std::optional<double> baseline_ms, double ms) {
  if (!baseline_ms || !(ms > 0)) return std::nullopt;
  return *baseline_ms / ms;
}

}  // namespace fpps::cli
