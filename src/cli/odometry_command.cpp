// fpps odometry: LiDAR odometry along a sequence (point-to-plane, constant
// velocity, against the previous scan or a local map). With no sequence it
// synthesises one and evaluates against its ground truth.
#include <stdlib.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "bench_stats.h"
#include "cli_support.h"
#include "commands.h"
#include "fpps/evaluation.h"
#include "fpps/frame_stream.h"
#include "fpps/io.h"
#include "fpps/odometry.h"
#include "fpps/synthetic_lidar.h"
#include "progress.h"
#include "validators.h"

namespace fpps::cli {
namespace {

struct OdometryFlags {
  std::string dir, topic, prior, poses, tum, csv, frames, init_model = "constant-velocity", map = "local",
                                                          deskew = "off", threshold = "fixed", velocity_by = "time",
                                                          coarse_to_fine = "on";
  OdometryOptions options;
  SequenceOptions sequence;
  std::size_t synthetic_frames = 100;
  IcpFlags icp{IcpSettings::odometry()};  // align and bench keep the paper's point-to-point
};

// A CSV field: quoted where it holds a comma or a quote (RFC 4180).
std::string csvField(const std::string& x) {
  if (x.find_first_of(",\"") == std::string::npos) return x;
  std::string q = "\"";
  for (char c : x) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string settings(const OdometryFlags& f) {
  std::ostringstream distance;
  distance << "max distance " << f.icp.max_correspondence_distance << " m";
  return methodName(f.icp.method) + ", " + (f.map == "local" ? "local map" : "frame to frame") + ", " +
         (!f.prior.empty()         ? "motion prior"
          : f.init_model == "none" ? "no"
                                   : f.init_model) +
         " prediction, deskew " + f.deskew + ", " +
         (f.threshold == "adaptive" ? "adaptive max distance" : distance.str());
}

// Each frame that failed to register, one line on stderr: the run went on
// with the prediction as its pose.
std::size_t reportUnregistered(const std::vector<FrameResult>& frames, const std::string& hint) {
  std::size_t n = 0;
  for (const auto& fr : frames)
    if (!fr.registered) {
      ++n;
      std::cerr << "fpps: warning: frame " << fr.frame << " not registered (" << toString(fr.stop) << hint
                << "): posed by the prediction, kept out of the map\n";
    }
  return n;
}

// Runs of consecutive frames as "3-7, 12, 15-16".
std::string frameRanges(const std::vector<std::size_t>& frames) {
  std::ostringstream s;
  for (std::size_t i = 0; i < frames.size();) {
    std::size_t j = i;
    while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1) ++j;
    s << (i ? ", " : "") << frames[i];
    if (j > i) s << "-" << frames[j];
    i = j + 1;
  }
  return s.str();
}

// Registration's own conditioning, where it says some motion was barely
// fixed by the scans: on stderr, before the summary.
void warnOfWeakFrames(const std::vector<FrameResult>& frames) {
  std::vector<std::size_t> weak;
  const FrameResult* worst = nullptr;
  for (const auto& fr : frames)
    if (fr.weaklyConstrained()) {
      weak.push_back(fr.frame);
      if (!worst || fr.conditioning.ratio < worst->conditioning.ratio) worst = &fr;
    }
  if (!worst) return;
  std::cerr << "fpps: warning: " << weak.size() << " of " << frames.size()
            << " frames weakly constrained (conditioning down to " << worst->conditioning.ratio << " at frame "
            << worst->frame << ", under " << kWeakConditioning << "): least fixed " << worst->conditioning.weakestName()
            << ", of the translations " << worst->conditioning.weakestTranslationName()
            << "; the poses along it rest on the prediction (a corridor, a tunnel?): see --csv's conditioning\n"
            << "fpps: weakly constrained frames: " << frameRanges(weak) << "\n";
}

int run(OdometryFlags& f) {
  std::unique_ptr<SyntheticDataset> synthetic;
  if (f.dir.empty()) {
    synthetic = std::make_unique<SyntheticDataset>(f.synthetic_frames);
    std::cerr << "fpps: no sequence given; synthesised " << f.synthetic_frames << " HDL-64E scans in "
              << synthetic->root() << "\n";
    f.dir = synthetic->sequence();
  }
  parseFrameRange(f.frames, f.options.first, f.options.last);
  f.options.constant_velocity = f.init_model == "constant-velocity";
  f.options.map = f.map == "local" ? MapMode::Local : MapMode::Frame;
  f.options.deskew = f.deskew == "on";
  f.options.adaptive_threshold = f.threshold == "adaptive";
  f.options.by_time = f.velocity_by == "time";
  f.options.coarse_to_fine = f.coarse_to_fine == "on";
  f.options.fitness = f.options.covariance = !f.csv.empty();  // only the CSV reports them
  const Sequence seq = openSequence(f.dir, f.topic, "odometry", f.sequence);
  if (!f.prior.empty()) f.options.prior = std::make_shared<MotionPrior>(MotionPrior::read(f.prior, seq.velo_to_cam));
  if (!seq.ground_truth_warning.empty()) std::cerr << "fpps: warning: " << seq.ground_truth_warning << "\n";
  IterativeClosestPoint icp(f.icp.backend, f.icp.options);
  f.icp.apply(icp);
  icp.hardwareInitialize();
  ProgressBar bar("odometry");
  const OdometryResult r = runOdometry(seq, icp, f.options, [&](std::size_t d, std::size_t t) { bar.update(d, t); });
  const std::size_t unregistered = reportUnregistered(r.frames, r.failure_hint);

  const std::size_t first = f.options.first;
  const Pose anchor = seq.ground_truth ? (*seq.ground_truth)[first] : Pose::Identity();
  const Trajectory cam = toCameraPoses(r.velodyne_poses, seq.velo_to_cam, anchor);
  if (!f.poses.empty()) writeKittiPoses(f.poses, cam);
  if (!f.tum.empty()) writeTumPoses(f.tum, cam, r.times);
  std::vector<double> latency, rmse, map_ms;
  for (const auto& fr : r.frames) {
    latency.push_back(fr.latency_ms);
    rmse.push_back(fr.rmse);
    map_ms.push_back(fr.map_ms);
  }
  std::vector<FrameError> errors;
  Trajectory gt;
  if (seq.ground_truth) {
    gt.assign(seq.ground_truth->begin() + long(first), seq.ground_truth->begin() + long(first + cam.size()));
    errors = relativePoseErrors(cam, gt);
  }
  if (!f.csv.empty()) {
    std::ofstream csv(f.csv);
    csv << "frame,registered,latency_ms,map_ms,iterations,converged,fitness,rmse,max_distance,conditioning,weakest,"
           "weakest_translation,std_rx_rad,std_ry_rad,std_rz_rad,std_tx_m,std_ty_m,std_tz_m"
        << (gt.empty() ? "" : ",trans_err_m,rot_err_deg") << "\n";
    for (std::size_t i = 0; i < r.frames.size(); ++i) {
      const auto& fr = r.frames[i];
      csv << fr.frame << "," << fr.registered << "," << fr.latency_ms << "," << fr.map_ms << "," << fr.iterations << ","
          << fr.converged << "," << fr.fitness << "," << fr.rmse << "," << fr.max_correspondence_distance << ","
          << fr.conditioning.ratio << "," << csvField(fr.conditioning.weakestName()) << ","
          << csvField(fr.conditioning.weakestTranslationName());
      const Eigen::Matrix<double, 6, 1> sd = fr.covariance.matrix.diagonal().cwiseSqrt();
      for (int k = 0; k < 6; ++k) csv << "," << (fr.covariance.valid ? sd(k) : NAN);
      if (!gt.empty()) csv << "," << errors[i].translation_m << "," << errors[i].rotation_deg;
      csv << "\n";
    }
  }
  warnOfWeakFrames(r.frames);
  double mean_rmse = 0;
  for (double x : rmse) mean_rmse += x / double(rmse.size());
  double mean_ms = 0, mean_map = 0, mean_target = 0;
  std::size_t max_target = 0;
  for (const auto& fr : r.frames) {
    mean_target += double(fr.target_points) / double(r.frames.size());
    max_target = std::max(max_target, fr.target_points);
  }
  for (std::size_t i = 0; i < latency.size(); ++i) {
    mean_ms += latency[i] / double(latency.size());
    mean_map += map_ms[i] / double(latency.size());
  }
  std::cout << "sequence " << seq.name << ", " << r.frames.size() - unregistered << " frames registered"
            << (unregistered ? ", " + std::to_string(unregistered) + " not (posed by the prediction)" : "")
            << ", backend " << icp.backend().description() << "\n"
            << "odometry: " << settings(f) << "\n"
            << "latency per frame: mean " << mean_ms << " ms, median " << quantile(latency, 0.5) << " ms, "
            << (latency.size() >= kP99Samples ? "p99 " + std::to_string(quantile(latency, 0.99)) + " ms"
                                              : "max " + std::to_string(quantile(latency, 1.0)) + " ms")
            << (f.map == "local" ? ", of it the map (update + grid build) " + std::to_string(mean_map) + " ms" : "")
            << "\n"
            << "target points per frame: mean " << mean_target << ", max " << max_target << "\n"
            << "mean inlier RMSE " << mean_rmse << " m\n";
  if (!gt.empty())
    printAccuracy(cam, gt, std::cout);
  else
    std::cout << "no ground truth: accuracy not evaluated\n";
  return 0;
}

}  // namespace

Verb addOdometry(CLI::App& app) {
  auto f = std::make_shared<OdometryFlags>();
  CLI::App* cmd = app.add_subcommand("odometry", "LiDAR odometry along a sequence (none given: a synthetic one)");
  addSequenceArgument(*cmd, f->dir, f->topic, false);
  cmd->add_option("--sample", f->options.sample, "source points per frame (0: all)");
  cmd->add_option(
         "--source-voxel", f->options.source_voxel,
         "spread the source: one point per voxel of this size (m) before sampling (0: off; default 1 with --map "
         "local, else off)")
      ->check(NonNegative);
  cmd->add_option("--prior", f->prior,
                  "predict each frame's motion from these poses (IMU, wheels, GNSS; KITTI by frame or TUM by time, "
                  "camera frame as --poses writes) instead of --init-model");
  cmd->add_option("--init-model", f->init_model, "initial guess per frame (default constant-velocity)")
      ->check(CLI::IsMember({"none", "constant-velocity"}));
  cmd->add_option("--velocity-by", f->velocity_by,
                  "constant velocity per second where the scans have stamps or times.txt (time, default) or per "
                  "frame")
      ->check(CLI::IsMember({"time", "frame"}));
  cmd->add_option("--coarse-to-fine", f->coarse_to_fine,
                  "first align at 3 sigma of the prediction's measured error where that exceeds the max distance "
                  "(on, default; off)")
      ->check(CLI::IsMember({"on", "off"}));
  cmd->add_option(
         "--map", f->map,
         "register against a local voxel map of the previous scans (local, default) or the previous scan (frame)")
      ->check(CLI::IsMember({"frame", "local"}));
  cmd->add_option("--voxel-size", f->options.local_map.voxel_size, "local map: voxel size (m)")->check(Positive);
  cmd->add_option("--points-per-voxel", f->options.local_map.points_per_voxel, "local map: points kept per voxel")
      ->check(Positive);
  cmd->add_option("--map-radius", f->options.local_map.radius, "local map: voxels kept within this radius (m)")
      ->check(Positive);
  cmd->add_flag("--with-last-scan", f->options.with_last_scan, "local map: plus the previous scan, whole");
  cmd->add_option("--map-voxel", f->options.map_voxel, "local map: scans enter it downsampled to this voxel (m)")
      ->check(Positive);
  cmd->add_option("--deskew", f->deskew, "motion-compensate scans by azimuth (on for raw spinning-LiDAR scans)")
      ->check(CLI::IsMember({"on", "off"}));
  cmd->add_option("--threshold", f->threshold,
                  "max correspondence distance: fixed (--max-correspondence-distance) or adaptive (KISS-ICP's)")
      ->check(CLI::IsMember({"fixed", "adaptive"}));
  cmd->add_option("--poses", f->poses, "write the trajectory (KITTI format, camera frame)");
  cmd->add_option("--tum", f->tum, "write the trajectory in TUM format");
  cmd->add_option("--csv", f->csv, "write per-frame latency, iterations, convergence, fitness, RMSE, errors");
  cmd->add_option("--frames", f->frames, "A:B, the first and last frame");
  cmd->add_flag("--velodyne-poses", f->sequence.velodyne_poses, "poses/NN.txt are Velodyne-frame poses (ignore Tr)");
  cmd->add_option("--synthetic-frames", f->synthetic_frames, "frames of the synthetic default sequence")
      ->check(CLI::Range(std::size_t(2), std::size_t(100000)));
  f->icp.add(*cmd);
  return {cmd, [f]() { return run(*f); }};
}

}  // namespace fpps::cli
