#include "bench_plot.h"

#include <map>
#include <stdexcept>
#include <vector>

#include "evaluation/svg_plot.h"

namespace fpps::cli {

namespace {
// fpps bench's own engines (their records say what ran) are named as fpps's;
// PCL and peers' records as they are.
std::string label(const nlohmann::json& record, const std::string& engine) {
  if (engine == "pcl") return "PCL";
  return record.contains("description") ? "fpps " + engine : engine;
}
}  // namespace

std::string benchPlotSvg(const nlohmann::json& records) {
  std::vector<std::string> order;  // sequences as first met
  std::map<std::string, std::vector<svg::Bar>> by_sequence;
  std::map<std::string, int> colour_of;  // by engine, in order of appearance
  for (const auto& r : records) {
    if (!r.is_object() || !r.contains("engine") || !r.contains("sequence") || !r.contains("median_ms") ||
        !r["median_ms"].is_number())
      throw std::invalid_argument("fpps: a bench record needs engine, sequence and median_ms: " + r.dump());
    const std::string seq = r["sequence"].is_string() ? r["sequence"].get<std::string>() : r["sequence"].dump();
    const double median = r["median_ms"].get<double>();
    const auto number = [&](const char* key) {
      return r.contains(key) && r[key].is_number() ? r[key].get<double>() : median;
    };
    const std::string engine = r["engine"].is_string() ? r["engine"].get<std::string>() : r["engine"].dump();
    if (!by_sequence.count(seq)) order.push_back(seq);
    const int colour = colour_of.emplace(engine, int(colour_of.size())).first->second;
    by_sequence[seq].push_back(
        {"sequence " + seq, label(r, engine), median, number("min_ms"), number("max_ms"), colour});
  }
  if (order.empty()) throw std::invalid_argument("fpps: no bench records to plot");
  std::vector<svg::Bar> bars;
  for (const auto& seq : order) bars.insert(bars.end(), by_sequence[seq].begin(), by_sequence[seq].end());
  return svg::barChart("latency per frame: median (bar), fastest to slowest frame (whisker)", "ms per frame", bars);
}

}  // namespace fpps::cli
