#pragma once
// fpps bench --plot: each engine's latency per frame as a bar.
#include <nlohmann/json.hpp>
#include <string>

namespace fpps::cli {

// One bar per record (fpps bench --json's: engine, sequence, median_ms and,
// where present, min_ms and max_ms for the whisker), grouped by sequence in
// the records' order; records of a peer (small_gicp, KISS-ICP) written in the
// same form stand beside fpps's.
std::string benchPlotSvg(const nlohmann::json& records);

}  // namespace fpps::cli
