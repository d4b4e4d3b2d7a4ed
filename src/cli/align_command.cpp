// fpps align: register one pair of clouds; with no clouds, a synthetic demo.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "fpps/io.h"
#include "fpps/sampling.h"
#include "fpps/synthetic.h"
#include "validators.h"

namespace fpps::cli {
namespace {

struct AlignFlags {
  std::string source, target, init, output, target_normals;
  std::size_t sample = 0;
  std::uint64_t seed = 1;
  int repeat = 1;
  bool json = false;
  IcpFlags icp;
};

double rotationDegrees(const Eigen::Matrix4d& T) {
  return Eigen::AngleAxisd(Eigen::Matrix3d(T.topLeftCorner<3, 3>())).angle() * 180.0 / M_PI;
}

struct Run {
  Eigen::Matrix4f transform;
  double init_ms = 0, median_ms = 0;
};

// hardwareInitialize (one-off: context, kernel build) is timed apart; each
// repeat re-sets the target so its preparation is inside align, as in PCL.
Run runAlign(IterativeClosestPoint& icp, const PointCloud& target, int repeat) {
  Run r;
  auto t0 = std::chrono::steady_clock::now();
  icp.hardwareInitialize();
  r.init_ms = millisecondsSince(t0);
  std::vector<double> times;
  for (int i = 0; i < repeat; ++i) {
    icp.setInputTarget(target);
    t0 = std::chrono::steady_clock::now();
    r.transform = icp.align();
    times.push_back(millisecondsSince(t0));
  }
  std::sort(times.begin(), times.end());
  r.median_ms = times[times.size() / 2];
  return r;
}

nlohmann::json report(IterativeClosestPoint& icp, const AlignFlags& f, std::size_t n_src, std::size_t n_tgt,
                      const Run& r) {
  nlohmann::json j;
  j["backend"] = icp.backend().name();
  j["backend_description"] = icp.backend().description();
  j["source_points"] = n_src;
  j["target_points"] = n_tgt;
  j["skipped_source_points"] = icp.getSkippedSourcePoints();
  j["skipped_target_points"] = icp.getSkippedTargetPoints();
  j["converged"] = icp.hasConverged();
  j["stop_reason"] = toString(icp.getStopReason());
  j["iterations"] = icp.getIterations();
  j["fitness"] = icp.getFitnessScore();
  j["rmse"] = std::sqrt(icp.getFitnessScore(f.icp.max_correspondence_distance * f.icp.max_correspondence_distance));
  j["time_ms"] = r.median_ms;
  j["init_ms"] = r.init_ms;
  j["repeat"] = f.repeat;
  std::vector<double> m;
  for (int row = 0; row < 4; ++row)
    for (int c = 0; c < 4; ++c) m.push_back(r.transform(row, c));
  j["transformation"] = m;
  const EstimateCovariance c = icp.getCovariance();
  std::vector<double> cov(c.matrix.data(), c.matrix.data() + 36);  // symmetric: row-major = column-major
  if (c.valid && c.matrix.allFinite()) {
    j["covariance"] = cov;
    const Eigen::Vector3d w = c.weakestTranslation();
    j["weakest_translation"] = {w.x(), w.y(), w.z()};
    j["weakest_translation_std"] = c.weakestTranslationStd();
  } else {
    j["covariance"] = nullptr;  // too few residuals, or a motion nothing fixes
  }
  return j;
}

void printSummary(const nlohmann::json& j) {
  std::cout << "backend      " << j["backend_description"].get<std::string>() << "\n"
            << "points       source " << j["source_points"] << ", target " << j["target_points"] << "\n"
            << "result       " << (j["converged"].get<bool>() ? "converged" : "NOT converged") << " ("
            << j["stop_reason"].get<std::string>() << ") after " << j["iterations"] << " iterations\n"
            << "fitness      " << j["fitness"] << " (PCL getFitnessScore), inlier RMSE " << j["rmse"] << " m\n"
            << "time         " << j["time_ms"] << " ms per align (+ " << j["init_ms"] << " ms one-off init)\n";
  if (!j["covariance"].is_null()) {
    const auto c = j["covariance"].get<std::vector<double>>();
    std::cout << "uncertainty  1 sigma: translation " << std::sqrt(c[21]) * 1000 << ", " << std::sqrt(c[28]) * 1000
              << ", " << std::sqrt(c[35]) * 1000 << " mm; rotation " << std::sqrt(c[0]) * 180 / M_PI * 3600 << ", "
              << std::sqrt(c[7]) * 180 / M_PI * 3600 << ", " << std::sqrt(c[14]) * 180 / M_PI * 3600
              << " arcsec; least fixed along (" << j["weakest_translation"][0].get<double>() << ", "
              << j["weakest_translation"][1].get<double>() << ", " << j["weakest_translation"][2].get<double>()
              << ")\n";
  }
  std::cout << "transform\n";
  const auto m = j["transformation"].get<std::vector<double>>();
  for (int r = 0; r < 4; ++r)
    std::cout << "  " << m[4 * r] << " " << m[4 * r + 1] << " " << m[4 * r + 2] << " " << m[4 * r + 3] << "\n";
}

// Two scans of one synthetic street; the source is seen from a pose moved by
// a known motion. ICP must recover it.
int runDemo(AlignFlags& f) {
  const Eigen::Matrix4f truth = rigidMotion(0.035, 0.004, -0.003, {0.8, -0.15, 0.03});
  const PointCloud target = sampleStreetScene(120000, 7, 1);
  const PointCloud source =
      transformed(sampleStreetScene(f.sample ? f.sample : kPaperSample, 7, 2), Eigen::Matrix4f(truth.inverse()));
  IterativeClosestPoint icp(f.icp.backend, f.icp.options);
  f.icp.apply(icp);
  icp.setInputSource(source);
  const Run r = runAlign(icp, target, f.repeat);
  const nlohmann::json j = report(icp, f, source.size(), target.size(), r);
  const Eigen::Matrix4d err = truth.cast<double>().inverse() * r.transform.cast<double>();
  const double t_err = err.topRightCorner<3, 1>().norm(), r_err = rotationDegrees(err);
  if (f.json) {
    nlohmann::json out = j;
    out["translation_error_m"] = t_err;
    out["rotation_error_deg"] = r_err;
    std::cout << out.dump() << "\n";
  } else {
    std::cout << "fpps demo: synthetic street scene, source moved by a known motion\n";
    printSummary(j);
    const auto t = truth.topRightCorner<3, 1>(), e = r.transform.topRightCorner<3, 1>();
    std::cout << "true motion      t = (" << t.transpose() << ") m, rotation " << rotationDegrees(truth.cast<double>())
              << " deg\nrecovered motion t = (" << e.transpose() << ") m, rotation "
              << rotationDegrees(r.transform.cast<double>()) << " deg\n"
              << "error            " << t_err * 100 << " cm, " << r_err << " deg\n";
  }
  // Point-to-point ICP slides slowly along the street: a few cm is its honest accuracy here.
  return (t_err < 0.05 && r_err < 0.2) ? 0 : 1;
}

int runPair(AlignFlags& f) {
  const PointCloud target = readCloud(f.target);
  PointCloud source = readCloud(f.source);
  if (f.sample) source = randomSample(finitePoints(source), f.sample, f.seed);
  IterativeClosestPoint icp(f.icp.backend, f.icp.options);
  f.icp.apply(icp);
  if (!f.init.empty()) icp.setTransformationMatrix(readMatrix(f.init));
  if (!f.target_normals.empty()) icp.setTargetNormals(readNormals(f.target_normals));
  icp.setInputSource(source);
  const Run r = runAlign(icp, target, f.repeat);
  const nlohmann::json j = report(icp, f, source.size(), target.size(), r);
  if (!f.output.empty()) writeCloud(f.output, transformed(source, r.transform));
  if (f.json)
    std::cout << j.dump() << "\n";
  else
    printSummary(j);
  if (icp.getStopReason() == StopReason::NotEnoughCorrespondences || icp.getStopReason() == StopReason::Degenerate) {
    std::cerr << "fpps: alignment failed: " << toString(icp.getStopReason()) << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

Verb addAlign(CLI::App& app) {
  auto f = std::make_shared<AlignFlags>();
  CLI::App* cmd = app.add_subcommand("align", "register a source cloud to a target (no clouds: synthetic demo)");
  cmd->add_option("--source", f->source, "source cloud (.bin, .pcd, .ply)");
  cmd->add_option("--target", f->target, "target cloud (.bin, .pcd, .ply)");
  cmd->add_option("--sample", f->sample, "use N randomly chosen source points");
  cmd->add_option("--seed", f->seed, "seed for --sample");
  cmd->add_option("--init", f->init, "initial guess: file with a 4x4 or 3x4 row-major matrix");
  cmd->add_option("--target-normals", f->target_normals,
                  "point-to-plane: the target's normals, from a .pcd's normal_x normal_y normal_z fields");
  cmd->add_option("--output", f->output, "write the aligned source here");
  cmd->add_option("--repeat", f->repeat, "run R times, report the median time")->check(Positive);
  cmd->add_flag("--json", f->json, "print one JSON object");
  f->icp.add(*cmd);
  return {cmd, [f]() {
            if (f->source.empty() != f->target.empty())
              throw CLI::ValidationError("align", "--source and --target go together");
            return f->source.empty() ? runDemo(*f) : runPair(*f);
          }};
}

}  // namespace fpps::cli
