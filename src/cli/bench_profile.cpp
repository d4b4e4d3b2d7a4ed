#include "bench_profile.h"

#include "bench_stats.h"

namespace fpps::cli {
namespace {

// a as a percentage of b, or "n/a" where the backend does not count.
std::string percent(std::uint64_t a, std::uint64_t b) {
  return b ? fixed(100.0 * double(a) / double(b), 1) + " %" : "n/a";
}

}  // namespace

void ProfileSums::add(double frame_ms, double input_ms, const AlignProfile& p) {
  ++frames_;
  frame_ms_ += frame_ms;
  input_ms_ += input_ms;
  sum_ += p;
}

double ProfileSums::restMs() const {
  return perFrame(frame_ms_ - input_ms_ - sum_.preparationMs() - sum_.search_ms - sum_.solve_ms);
}

std::string ProfileSums::markdownHeader() {
  return "| sequence | engine | frame | input | target | source | search prep | normals | search | per iteration | "
         "solve | rest | by cache | searched | collected | candidates per search |\n"
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
}

std::string ProfileSums::markdownRow(const std::string& sequence, const std::string& engine) const {
  const SearchCounts& c = sum_.counts;
  const std::uint64_t searches = c.searched + c.collected;
  std::string row = "| " + sequence + " | " + engine;
  for (double ms :
       {frame_ms_, input_ms_, sum_.target_ms, sum_.source_ms, sum_.search_prep_ms, sum_.normals_ms, sum_.search_ms})
    row += " | " + fixed(perFrame(ms), 2);
  return row + " | " + (sum_.iterations > 0 ? fixed(sum_.search_ms / sum_.iterations, 3) : "n/a") + " | " +
         fixed(perFrame(sum_.solve_ms), 2) + " | " + fixed(restMs(), 2) + " | " + percent(c.by_cache, c.queries) +
         " | " + percent(c.searched, c.queries) + " | " + percent(c.collected, c.queries) + " | " +
         (searches ? fixed(double(c.candidates) / double(searches), 1) : "n/a") + " |\n";
}

nlohmann::json ProfileSums::json() const {
  const SearchCounts& c = sum_.counts;
  return {{"frame_ms", perFrame(frame_ms_)},
          {"input_ms", perFrame(input_ms_)},
          {"target_ms", perFrame(sum_.target_ms)},
          {"source_ms", perFrame(sum_.source_ms)},
          {"search_prep_ms", perFrame(sum_.search_prep_ms)},
          {"normals_ms", perFrame(sum_.normals_ms)},
          {"search_ms", perFrame(sum_.search_ms)},
          {"solve_ms", perFrame(sum_.solve_ms)},
          {"rest_ms", restMs()},
          {"iterations", perFrame(sum_.iterations)},
          {"queries", perFrame(double(c.queries))},
          {"by_cache", perFrame(double(c.by_cache))},
          {"searched", perFrame(double(c.searched))},
          {"collected", perFrame(double(c.collected))},
          {"candidates", perFrame(double(c.candidates))}};
}

}  // namespace fpps::cli
