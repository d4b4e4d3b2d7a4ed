#include "cli_support.h"

#include <stdlib.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "fpps/frame_stream.h"
#include "fpps/io.h"
#include "fpps/synthetic_lidar.h"

namespace fpps::cli {

void parseFrameRange(const std::string& spec, std::size_t& first, std::size_t& last) {
  if (spec.empty()) return;
  const auto colon = spec.find(':');
  try {
    if (colon == std::string::npos) throw std::invalid_argument(spec);
    first = std::stoul(spec.substr(0, colon));
    if (colon + 1 < spec.size()) last = std::stoul(spec.substr(colon + 1));
  } catch (const std::exception&) {
    throw CLI::ValidationError("--frames", "expected A:B (first and last frame), got '" + spec + "'");
  }
  if (first > last) throw CLI::ValidationError("--frames", "A:B needs A <= B, got '" + spec + "'");
}

std::vector<std::size_t> chosenFrames(const std::string& spec, std::size_t every, const Sequence& seq,
                                      const std::string& who) {
  std::size_t first = 0, last = seq.scans.empty() ? 0 : seq.scans.size() - 1;
  parseFrameRange(spec, first, last);
  std::vector<std::size_t> frames;
  for (std::size_t i = first; i < seq.scans.size() && i <= last; i += std::max<std::size_t>(every, 1))
    frames.push_back(i);
  if (frames.empty())
    throw std::invalid_argument("fpps: " + who + ": frames " + std::to_string(first) + " to " + std::to_string(last) +
                                " asked, sequence " + seq.name + " has " + std::to_string(seq.scans.size()));
  return frames;
}

Sequence openSequence(const std::string& dir, const std::string& topic, const std::string& verb,
                      const SequenceOptions& options) {
  if (dir == "-") return readFrameStream(stdin, "standard input");
  if (!topic.empty())
    throw CLI::ValidationError("--topic", "names a recording's topic, but " + dir + " is not a recording");
  if (isRosRecording(dir))
    throw IoError(dir +
                  " is a ROS recording: the Python package's fpps command reads recordings (pip install . in "
                  "fpps's checkout, then fpps " +
                  verb + " " + dir + " --topic TOPIC ...); this build's tool reads folders of scans");
  return readSequence(dir, options);
}

void addSequenceArgument(CLI::App& cmd, std::string& dir, std::string& topic, bool required) {
  cmd.add_option("sequence", dir,
                 "KITTI sequence directory (with velodyne/), a folder of scans, or - (a frame stream on standard "
                 "input); the pip-installed fpps also reads ROS 1/2 bags and MCAP")
      ->required(required);
  cmd.add_option("--topic", topic, "recordings: the PointCloud2 topic (default: the only one)");
}

SyntheticDataset::SyntheticDataset(std::size_t frames) {
  char tmpl[] = "/tmp/fpps-synthetic-XXXXXX";
  if (!::mkdtemp(tmpl)) throw std::runtime_error("fpps: cannot create a temporary folder");
  root_ = tmpl;
  SyntheticLidarOptions o;
  o.frames = frames;
  sequence_ = writeSyntheticKitti(root_, "00", o);
}

SyntheticDataset::~SyntheticDataset() {
  std::error_code ignored;
  std::filesystem::remove_all(root_, ignored);
}

}  // namespace fpps::cli
