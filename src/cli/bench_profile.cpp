#include "bench_profile.h"

#include <cstdio>

namespace fpps::cli {
namespace {

std::string number(double v, const char* format) {
  char text[64];
  std::snprintf(text, sizeof text, format, v);
  return text;
}

// a as a percentage of b, or "n/a" where the backend does not count.
std::string percent(std::uint64_t a, std::uint64_t b) {
  return b ? number(100.0 * double(a) / double(b), "%.1f %%") : "n/a";
}

}  // namespace

void ProfileSums::add(double frame_ms, double input_ms, const AlignProfile& p) {
  ++frames_;
  frame_ms_ += frame_ms;
  input_ms_ += input_ms;
  iterations_ += p.iterations;
  sum_.target_ms += p.target_ms;
  sum_.source_ms += p.source_ms;
  sum_.search_prep_ms += p.search_prep_ms;
  sum_.normals_ms += p.normals_ms;
  sum_.search_ms += p.search_ms;
  sum_.solve_ms += p.solve_ms;
  sum_.counts += p.counts;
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
  const char* ms = "%.2f";
  return "| " + sequence + " | " + engine + " | " + number(perFrame(frame_ms_), ms) + " | " +
         number(perFrame(input_ms_), ms) + " | " + number(perFrame(sum_.target_ms), ms) + " | " +
         number(perFrame(sum_.source_ms), ms) + " | " + number(perFrame(sum_.search_prep_ms), ms) + " | " +
         number(perFrame(sum_.normals_ms), ms) + " | " + number(perFrame(sum_.search_ms), ms) + " | " +
         (iterations_ > 0 ? number(sum_.search_ms / iterations_, "%.3f") : "n/a") + " | " +
         number(perFrame(sum_.solve_ms), ms) + " | " + number(restMs(), ms) + " | " + percent(c.by_cache, c.queries) +
         " | " + percent(c.searched, c.queries) + " | " + percent(c.collected, c.queries) + " | " +
         (searches ? number(double(c.candidates) / double(searches), "%.1f") : "n/a") + " |\n";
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
          {"iterations", perFrame(iterations_)},
          {"queries", perFrame(double(c.queries))},
          {"by_cache", perFrame(double(c.by_cache))},
          {"searched", perFrame(double(c.searched))},
          {"collected", perFrame(double(c.collected))},
          {"candidates", perFrame(double(c.candidates))}};
}

}  // namespace fpps::cli
