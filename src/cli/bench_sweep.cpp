// fpps bench --sweep: how one iteration and one frame grow with the source
// (1k-64k points, target ~122k) and with the target (10k-500k, source 4096),
// per engine (--engines; default every fpps engine), on synthetic street scenes (denser as the
// target grows), with the candidates a search examined (cpu). Writes CSV and an SVG chart.
#include <chrono>
#include <fstream>
#include <iostream>
#include <stdexcept>

#include "bench_stats.h"
#include "commands.h"
#include "fpps/sampling.h"
#include "fpps/synthetic.h"
#include "svg_chart.h"

namespace fpps::cli {

int runSweep(const IcpFlags& flags, const std::vector<std::string>& engines, const std::string& csv_path,
             const std::string& svg_path) {
  const std::vector<std::size_t> sources = {1000, 4096, 16384, 65536}, targets = {10000, 40000, 122000, 500000};
  for (const auto& name : engines)
    if (name == "pcl") throw std::invalid_argument("fpps: bench --sweep times fpps's engines only, not 'pcl'");
  std::ofstream csv(csv_path);
  csv << "engine,axis,source_points,target_points,iteration_ms,frame_ms,iterations,candidates_per_search,"
         "answered_by_cache\n";
  std::map<std::string, SeriesPoints> by_source, by_target;
  const Eigen::Matrix4f motion = rigidMotion(0.01, 0, 0, {0.3, 0.05, 0});
  for (const auto& name : engines) {
    BackendOptions o = flags.options;
    std::string backend = name;
    if (name == "opencl-brute") backend = "opencl", o.search = "brute";
    IterativeClosestPoint icp(backend, o);
    flags.apply(icp);
    icp.hardwareInitialize();
    for (int axis = 0; axis < 2; ++axis)
      for (std::size_t k = 0; k < 4; ++k) {
        const std::size_t ns = axis == 0 ? sources[k] : 4096, nt = axis == 0 ? 122000 : targets[k];
        const PointCloud target = sampleStreetScene(nt, 7, 1);
        const PointCloud source = transformed(sampleStreetScene(ns, 7, 2), motion);
        icp.setInputTarget(target);
        icp.setInputSource(source);
        const double pairs = double(ns) * double(nt);
        // Brute force beyond ~2e9 pairs per iteration: one iteration only (a frame would take minutes).
        const bool frame = name != "opencl-brute" || pairs < 2e9;
        icp.setMaximumIterations(1);
        icp.align();  // preparation
        auto t0 = std::chrono::steady_clock::now();
        icp.align();
        const double iteration_ms = millisecondsSince(t0);
        double frame_ms = -1;
        SearchCounts counts;
        icp.setMaximumIterations(flags.max_iterations);
        if (frame) {
          icp.setInputTarget(target);
          t0 = std::chrono::steady_clock::now();
          icp.align();
          frame_ms = millisecondsSince(t0);
          counts = icp.getLastProfile().counts;
        }
        const std::uint64_t searches = counts.searched + counts.collected;
        csv << name << "," << (axis == 0 ? "source" : "target") << "," << ns << "," << nt << "," << iteration_ms << ","
            << frame_ms << "," << (frame ? icp.getIterations() : -1) << ","
            << (searches ? std::to_string(double(counts.candidates) / double(searches)) : "") << ","
            << (counts.queries ? std::to_string(double(counts.by_cache) / double(counts.queries)) : "") << "\n";
        (axis == 0 ? by_source : by_target)[name].push_back({double(axis == 0 ? ns : nt), iteration_ms});
        std::cerr << "sweep: " << name << " " << ns << " x " << nt << ": " << iteration_ms << " ms/iteration\n";
      }
  }
  std::ofstream svg(svg_path);
  svg << logLogChart("one iteration vs source size (target 122k)", "source points", "ms", by_source)
      << logLogChart("one iteration vs target size (source 4096)", "target points", "ms", by_target);
  std::cout << "sweep written to " << csv_path << " and " << svg_path << "\n";
  return 0;
}

}  // namespace fpps::cli
