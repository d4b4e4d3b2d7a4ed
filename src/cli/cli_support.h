#pragma once
// Pieces the sequence verbs (odometry, bench, map, localize) share.
#include <CLI/CLI.hpp>
#include <string>
#include <utility>
#include <vector>

#include "fpps/sequence.h"

namespace fpps::cli {

// "A:B" (or "A:") as first and last frame; CLI::ValidationError otherwise.
// Leaves first/last untouched for an empty spec.
void parseFrameRange(const std::string& spec, std::size_t& first, std::size_t& last);

// The frames of `seq` that --frames A:B and --every N choose (a range past
// the end ends at the last frame); std::invalid_argument naming the range
// and the sequence's frames when none is left.
std::vector<std::size_t> chosenFrames(const std::string& spec, std::size_t every, const Sequence& seq,
                                      const std::string& who);

// The scans a sequence verb (odometry, map, localize) reads: a folder, or
// "-", a frame stream on standard input, which the Python package's fpps
// command writes from a ROS bag or MCAP recording (`topic` is its flag; a
// recording named here, or a topic without one, is an error that says so).
Sequence openSequence(const std::string& dir, const std::string& topic, const std::string& verb,
                      const SequenceOptions& options);
// Adds the sequence argument and --topic, as every sequence verb names them.
void addSequenceArgument(CLI::App& cmd, std::string& dir, std::string& topic, bool required);

// A synthetic KITTI-layout dataset in a fresh temporary folder, removed when
// this object goes away.
class SyntheticDataset {
 public:
  explicit SyntheticDataset(std::size_t frames);
  ~SyntheticDataset();
  SyntheticDataset(const SyntheticDataset&) = delete;
  SyntheticDataset& operator=(const SyntheticDataset&) = delete;
  const std::string& root() const { return root_; }
  const std::string& sequence() const { return sequence_; }  // root/sequences/00

 private:
  std::string root_, sequence_;
};

}  // namespace fpps::cli
