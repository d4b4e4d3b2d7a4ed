// fpps localize: every scan of a sequence registered against a prior map
// (prepared once), from the last good pose; a lost frame is posed by the
// prediction, reported on stderr and in --csv, and the exit status is 1.
#include <fstream>
#include <iostream>

#include "bench_stats.h"
#include "cli_support.h"
#include "commands.h"
#include "fpps/io.h"
#include "fpps/localizer.h"
#include "fpps/map_tiles.h"
#include "validators.h"

namespace fpps::cli {
namespace {

struct LocalizeFlags {
  std::string map, dir, topic, init, poses, csv, frames;
  std::size_t every = 1;
  LocalizerOptions options;
  SequenceOptions sequence;
  IcpFlags icp{IcpSettings::odometry()};
};

void writeCsv(const std::string& path, const std::vector<LocalizedFrame>& frames,
              const std::vector<std::size_t>& indices) {
  std::ofstream csv(path);
  csv << "frame,lost,recovered,inlier_share,rmse,iterations,latency_ms,map_points,tiles_ms,x,y,z,std_tx_m,std_ty_m,std_"
         "tz_m\n";
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const auto& f = frames[k];
    csv << indices[k] << "," << f.lost << "," << f.recovered << "," << f.inlier_share << "," << f.rmse << ","
        << f.iterations << "," << f.latency_ms << "," << f.map_points << "," << f.tiles_ms << "," << f.pose(0, 3) << ","
        << f.pose(1, 3) << "," << f.pose(2, 3);
    const Eigen::Vector3d sd = f.covariance.translationStd();
    for (int i = 0; i < 3; ++i) csv << "," << (f.covariance.valid ? sd(i) : NAN);
    csv << "\n";
  }
  if (!csv) throw std::runtime_error("fpps: cannot write " + path);
}

int run(LocalizeFlags& f) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool tiled = isTileDirectory(f.map);
  std::shared_ptr<const PointCloud> map;
  std::shared_ptr<const TileDirectory> tiles;
  if (tiled)
    tiles = std::make_shared<const TileDirectory>(f.map);
  else
    map = std::make_shared<const PointCloud>(readCloud(f.map));
  const Sequence seq = openSequence(f.dir, f.topic, "localize", f.sequence);
  IterativeClosestPoint icp(f.icp.backend, f.icp.options);
  f.icp.apply(icp);
  icp.hardwareInitialize();
  const Pose init = readMatrix(f.init).cast<double>();
  Localizer localizer = tiled ? Localizer(icp, tiles, init, f.options) : Localizer(icp, map, init, f.options);
  const double load_ms = millisecondsSince(t0);
  const std::vector<std::size_t> chosen = chosenFrames(f.frames, f.every, seq, "localize");
  std::vector<std::size_t> indices;
  Trajectory written;
  std::size_t lost = 0, recovered = 0;
  std::vector<double> latency;
  for (std::size_t i : chosen) {
    const LocalizedFrame r = localizer.localize(seq.readScan(i).points);
    indices.push_back(i);
    latency.push_back(r.latency_ms);
    if (r.lost) {
      ++lost;
      std::cerr << "fpps: frame " << i << " lost: " << fixed(100 * r.inlier_share, 1)
                << " % of its points near the map, RMSE " << fixed(r.rmse, 3)
                << " m; posed by the prediction (--poses), flagged in --csv\n";
    } else {
      recovered += r.recovered;
      if (r.recovered) std::cerr << "fpps: frame " << i << " found again by the search\n";
    }
    written.push_back(r.pose);  // one pose a frame, a lost one's the prediction: the file's lines stay the frames
  }
  if (!f.poses.empty()) writeKittiPoses(f.poses, written);
  if (!f.csv.empty()) writeCsv(f.csv, localizer.frames(), indices);
  std::size_t max_resident = 0;
  for (const LocalizedFrame& r : localizer.frames()) max_resident = std::max(max_resident, r.map_points);
  const std::string against = tiled ? std::to_string(tiles->points()) + " map points in " +
                                          std::to_string(tiles->tiles()) + " tiles (" + f.map + "; resident at most " +
                                          std::to_string(max_resident) + " points, " +
                                          std::to_string(localizer.tiles()->loads()) + " tile loads, " +
                                          std::to_string(localizer.tiles()->drops()) + " drops)"
                                    : std::to_string(map->size()) + " map points (" + f.map + ")";
  std::cout << "localize: " << indices.size() << " frames of " << seq.name << " against " << against << ", " << lost
            << " lost, " << recovered << " found by the search\n"
            << "map loaded in " << fixed(load_ms, 1) << " ms; time per frame: median "
            << fixed(quantile(latency, 0.5), 2) << " ms, max "
            << fixed(*std::max_element(latency.begin(), latency.end()), 2)
            << " ms (the first frame prepares the map)\n";
  return lost ? 1 : 0;
}

}  // namespace

Verb addLocalize(CLI::App& app) {
  auto f = std::make_shared<LocalizeFlags>();
  CLI::App* cmd = app.add_subcommand("localize", "register every scan of a sequence against a prior map");
  addSequenceArgument(*cmd, f->dir, f->topic, true);
  cmd->add_option("--map", f->map, "the map (.pcd, .ply, .bin or a tile directory), as fpps map writes it")->required();
  cmd->add_option("--tile-range", f->options.tile_range,
                  "a tiled map: load the tiles within this range (m) of the vehicle; scan points beyond it unused")
      ->check(Positive);
  cmd->add_option("--init", f->init, "the first scan's pose in the map: a file with a 4x4 or 3x4 matrix")->required();
  cmd->add_option("--poses", f->poses, "write the landed frames' poses, map <- Velodyne (KITTI format)");
  cmd->add_option("--csv", f->csv, "write one row per frame: lost, found by the search, inlier share, RMSE, time");
  cmd->add_option("--frames", f->frames, "A:B, the first and last frame");
  cmd->add_option("--every", f->every, "every Nth frame from the first")->check(Positive);
  cmd->add_option("--min-inlier-share", f->options.min_inlier_share,
                  "a frame lands with at least this share of its points near the map")
      ->check(CLI::Range(0.01, 1.0));
  cmd->add_option("--max-rmse", f->options.max_rmse, "... and their RMSE at most this (m)")->check(Positive);
  cmd->add_flag("--velodyne-poses", f->sequence.velodyne_poses, "poses/NN.txt are Velodyne-frame poses (ignore Tr)");
  f->icp.add(*cmd);
  return {cmd, [f]() { return run(*f); }};
}

}  // namespace fpps::cli
