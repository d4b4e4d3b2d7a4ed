// fpps odometry: frame-to-frame registration along a sequence. With no
// sequence it synthesises one and evaluates against its ground truth.
#include <stdlib.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "commands.h"
#include "fpps/evaluation.h"
#include "fpps/odometry.h"
#include "fpps/synthetic_lidar.h"
#include "progress.h"

namespace fpps::cli {
namespace {

struct OdometryFlags {
  std::string dir, poses, tum, csv, frames, init_model = "none";
  OdometryOptions options;
  std::size_t synthetic_frames = 100;
  IcpFlags icp;
};

void parseFrames(const std::string& spec, OdometryOptions& o) {
  if (spec.empty()) return;
  const auto colon = spec.find(':');
  try {
    if (colon == std::string::npos) throw std::invalid_argument(spec);
    o.first = std::stoul(spec.substr(0, colon));
    if (colon + 1 < spec.size()) o.last = std::stoul(spec.substr(colon + 1));
  } catch (const std::exception&) {
    throw CLI::ValidationError("--frames", "expected A:B (first and last frame), got '" + spec + "'");
  }
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(p * double(v.size() - 1) + 0.5))];
}

// Removes the synthesised sequence when the command ends.
struct TempDir {
  std::string path;
  ~TempDir() {
    std::error_code ignored;
    if (!path.empty()) std::filesystem::remove_all(path, ignored);
  }
};

int run(OdometryFlags& f) {
  TempDir synthetic;
  if (f.dir.empty()) {
    char tmpl[] = "/tmp/fpps-synthetic-XXXXXX";
    if (!::mkdtemp(tmpl)) throw std::runtime_error("fpps: cannot create a temporary folder");
    SyntheticLidarOptions so;
    so.frames = f.synthetic_frames;
    std::cerr << "fpps: no sequence given; synthesising " << so.frames << " HDL-64E scans in " << tmpl << "\n";
    synthetic.path = tmpl;
    f.dir = writeSyntheticKitti(tmpl, "00", so);
  }
  parseFrames(f.frames, f.options);
  f.options.constant_velocity = f.init_model == "constant-velocity";
  const Sequence seq = readSequence(f.dir);
  IterativeClosestPoint icp(f.icp.backend, f.icp.options);
  f.icp.apply(icp);
  icp.hardwareInitialize();
  ProgressBar bar("odometry");
  const OdometryResult r = runOdometry(seq, icp, f.options, [&](std::size_t d, std::size_t t) { bar.update(d, t); });

  const std::size_t first = f.options.first;
  const Pose anchor = seq.ground_truth ? (*seq.ground_truth)[first] : Pose::Identity();
  const Trajectory cam = toCameraPoses(r.velodyne_poses, seq.velo_to_cam, anchor);
  if (!f.poses.empty()) writeKittiPoses(f.poses, cam);
  if (!f.tum.empty()) {
    std::vector<double> t(seq.times.begin() + long(std::min(first, seq.times.size())), seq.times.end());
    writeTumPoses(f.tum, cam, t);
  }
  std::vector<double> latency, rmse;
  for (const auto& fr : r.frames) {
    latency.push_back(fr.latency_ms);
    rmse.push_back(fr.rmse);
  }
  std::vector<FrameError> errors;
  Trajectory gt;
  if (seq.ground_truth) {
    gt.assign(seq.ground_truth->begin() + long(first), seq.ground_truth->begin() + long(first + cam.size()));
    errors = relativePoseErrors(cam, gt);
  }
  if (!f.csv.empty()) {
    std::ofstream csv(f.csv);
    csv << "frame,latency_ms,iterations,converged,fitness,rmse" << (gt.empty() ? "" : ",trans_err_m,rot_err_deg")
        << "\n";
    for (std::size_t i = 0; i < r.frames.size(); ++i) {
      const auto& fr = r.frames[i];
      csv << fr.frame << "," << fr.latency_ms << "," << fr.iterations << "," << fr.converged << "," << fr.fitness << ","
          << fr.rmse;
      if (!gt.empty()) csv << "," << errors[i].translation_m << "," << errors[i].rotation_deg;
      csv << "\n";
    }
  }
  double mean_rmse = 0;
  for (double x : rmse) mean_rmse += x / double(rmse.size());
  double mean_ms = 0;
  for (double x : latency) mean_ms += x / double(latency.size());
  std::cout << "sequence " << seq.name << ", " << r.frames.size() << " frame pairs, backend "
            << icp.backend().description() << "\n"
            << "latency per frame: mean " << mean_ms << " ms, median " << percentile(latency, 0.5) << " ms, p99 "
            << percentile(latency, 0.99) << " ms\n"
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
  cmd->add_option("sequence", f->dir, "KITTI sequence directory (with velodyne/) or a folder of scans");
  cmd->add_option("--sample", f->options.sample, "source points per frame (0: all)");
  cmd->add_option("--init-model", f->init_model, "initial guess per frame")
      ->check(CLI::IsMember({"none", "constant-velocity"}));
  cmd->add_option("--poses", f->poses, "write the trajectory (KITTI format, camera frame)");
  cmd->add_option("--tum", f->tum, "write the trajectory in TUM format");
  cmd->add_option("--csv", f->csv, "write per-frame latency, iterations, convergence, fitness, RMSE, errors");
  cmd->add_option("--frames", f->frames, "A:B, the first and last frame");
  cmd->add_option("--synthetic-frames", f->synthetic_frames, "frames of the synthetic default sequence")
      ->check(CLI::Range(std::size_t(2), std::size_t(100000)));
  f->icp.add(*cmd);
  return {cmd, [f]() { return run(*f); }};
}

}  // namespace fpps::cli
