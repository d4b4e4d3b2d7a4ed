// fpps map: scans placed by given poses (odometry's or the ground truth's),
// merged and voxel-thinned into one map cloud for fpps localize.
#include <Eigen/LU>
#include <iostream>

#include "cli_support.h"
#include "commands.h"
#include "fpps/io.h"
#include "fpps/localizer.h"
#include "fpps/map_tiles.h"
#include "validators.h"

namespace fpps::cli {
namespace {

struct MapFlags {
  std::string dir, topic, poses, out, frames;
  double voxel = kMapVoxel, tile_size = 0;
  std::size_t every = 1;
  SequenceOptions sequence;
};

// KITTI camera-frame poses (as fpps odometry and KITTI's ground truth write
// them) as map <- Velodyne poses, the map's frame the first pose's Velodyne.
Trajectory velodynePoses(const Trajectory& camera, const Eigen::Matrix4d& velo_to_cam) {
  Trajectory v;
  for (const Pose& P : camera) v.push_back(velo_to_cam.inverse() * camera.front().inverse() * P * velo_to_cam);
  return v;
}

int run(const MapFlags& f) {
  const Sequence seq = openSequence(f.dir, f.topic, "map", f.sequence);
  const Trajectory poses = velodynePoses(readKittiPoses(f.poses), seq.velo_to_cam);
  const std::vector<std::size_t> frames = chosenFrames(f.frames, f.every, seq, "map");
  const PointCloud map = buildMap(seq, poses, frames, f.voxel);
  const std::string tiles =
      f.tile_size > 0 ? " as " + std::to_string(writeMapTiles(f.out, map, f.tile_size)) + " tiles" : "";
  if (f.tile_size <= 0) writeCloud(f.out, map);
  std::cout << "map: " << frames.size() << " scans of " << seq.name << " (frames " << frames.front() << " to "
            << frames.back() << (f.every > 1 ? ", every " + std::to_string(f.every) : "") << "), " << map.size()
            << " points in " << f.voxel << " m voxels, written to " << f.out << tiles << "\n";
  return 0;
}

}  // namespace

Verb addMap(CLI::App& app) {
  auto f = std::make_shared<MapFlags>();
  CLI::App* cmd = app.add_subcommand("map", "merge scans placed by their poses into a map for fpps localize");
  addSequenceArgument(*cmd, f->dir, f->topic, true);
  cmd->add_option("--poses", f->poses, "poses of the scans (KITTI format, camera frame, as odometry writes)")
      ->required();
  cmd->add_option("--out", f->out,
                  "the map (.pcd, .ply or .bin; with --tile-size a tile directory), in the first pose's Velodyne "
                  "frame")
      ->required();
  cmd->add_option("--tile-size", f->tile_size,
                  "write the map as a directory of square tiles of this size (m; fpps localize then loads only "
                  "those about the vehicle)")
      ->check(Positive);
  cmd->add_option("--voxel", f->voxel, "keep one point per voxel of this size (m; 0: all)")->check(NonNegative);
  cmd->add_option("--frames", f->frames, "A:B, the first and last frame");
  cmd->add_option("--every", f->every, "every Nth frame from the first")->check(Positive);
  cmd->add_flag("--velodyne-poses", f->sequence.velodyne_poses, "poses/NN.txt are Velodyne-frame poses (ignore Tr)");
  return {cmd, [f]() { return run(*f); }};
}

}  // namespace fpps::cli
