// fpps synth: write a synthetic KITTI-layout LiDAR sequence.
#include <iostream>

#include "commands.h"
#include "fpps/synthetic_lidar.h"

namespace fpps::cli {

Verb addSynth(CLI::App& app) {
  auto out = std::make_shared<std::string>();
  auto seq = std::make_shared<std::string>("00");
  auto o = std::make_shared<SyntheticLidarOptions>();
  CLI::App* cmd = app.add_subcommand(
      "synth", "write a synthetic LiDAR sequence (HDL-64E, VLP-16 or OS-128; street or corridor) in KITTI's layout");
  cmd->add_option("--out", *out, "dataset root to write (sequences/NN/..., poses/NN.txt)")->required();
  cmd->add_option("--frames", o->frames, "number of scans")->check(CLI::Range(std::size_t(1), std::size_t(100000)));
  cmd->add_option("--seed", o->seed, "scene and noise seed");
  cmd->add_option("--sequence", *seq, "sequence name (NN)");
  auto sensor = std::make_shared<std::string>("hdl64");
  auto scene = std::make_shared<std::string>("street");
  cmd->add_option("--sensor", *sensor,
                  "hdl64 (Velodyne HDL-64E, default), vlp16 (VLP-16), os128 (Ouster OS-128, organized), rosette "
                  "(a Livox Avia-like 70 x 77 degree non-repetitive solid-state sensor, ~5k points a scan)")
      ->check(CLI::IsMember({"hdl64", "vlp16", "os128", "rosette"}));
  cmd->add_option("--scene", *scene, "street (default) or corridor (bare walls: weakly constrained along it)")
      ->check(CLI::IsMember({"street", "corridor"}));
  cmd->add_option("--heading-swing", o->heading_swing_deg,
                  "swing the sensor's heading this many degrees left and right in turn (handheld motion)")
      ->check(CLI::Range(0.0, 45.0));
  cmd->add_flag("--moving-sweep", o->moving_sweep,
                "the sensor moves while it sweeps (each ray from where it is at its capture time); scans are then "
                "written as .pcd with each point's capture time (field time), for --deskew on");
  cmd->add_option("--sweep-start", o->sweep_start_deg,
                  "--moving-sweep: the azimuth the sweep starts at (degrees; 180, behind, is KITTI's)")
      ->check(CLI::Range(-360.0, 360.0));
  return {cmd, [=]() {
            o->sensor = syntheticSensor(*sensor);
            o->scene = syntheticScene(*scene);
            const std::string dir = writeSyntheticKitti(*out, *seq, *o);
            std::cout << "wrote " << o->frames << " scans to " << dir << " (ground truth in " << *out << "/poses/"
                      << *seq << ".txt)\n";
            return 0;
          }};
}

}  // namespace fpps::cli
