// agrivo eval GROUND_TRUTH ESTIMATE: end-point error, ATE, RPE and the KITTI metric of an
// estimated trajectory against its ground truth (docs/eval.md).

#include <fmt/format.h>

#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "agrivo/core/error.h"
#include "agrivo/eval/evaluate.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/io/trajectory_io.h"
#include "commands.h"

namespace agrivo::cli {
namespace {

struct EvalArgs {
  std::string gt_file;
  std::string est_file;
  std::string align = "none";
  std::string format = "auto";
  std::string gt_times;
  std::string est_times;
  double kitti_period_s = 0.1;
  double max_diff_s = 0.01;
  double offset_s = 0.0;
  double delta = 1.0;
  std::string delta_unit = "f";
  bool all_pairs = false;
  bool kitti = false;
  bool json = false;
};

bool isKitti(TrajectoryFormat f) {
  return f == TrajectoryFormat::kKitti || f == TrajectoryFormat::kKittiIndexed;
}

nlohmann::json statsJson(const ErrorStatistics& s) {
  return {{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"std", s.std},
          {"min", s.min},   {"max", s.max},   {"sse", s.sse},       {"count", s.count}};
}

nlohmann::json toJson(const EvalArgs& a, const LoadedTrajectory& gt, const LoadedTrajectory& est,
                      const EvaluationOptions& o, const EvaluationResult& r) {
  nlohmann::json j;
  j["ground_truth"] = {
      {"file", gt.file.string()}, {"format", toString(gt.format)}, {"poses", gt.trajectory.size()}};
  j["estimate"] = {{"file", est.file.string()},
                   {"format", toString(est.format)},
                   {"poses", est.trajectory.size()}};
  j["association"] = {{"method", o.associate_by_frame_id ? "frame_id" : "time"},
                      {"max_diff_s", o.association.max_diff_s},
                      {"offset_s", o.association.offset_s},
                      {"pairs", r.num_pairs}};
  j["alignment"] = {
      {"method", toString(o.alignment)},
      {"scale", r.alignment.scale},
      {"rotation_deg", rad2deg(r.alignment.T_gt_est.rotationAngle())},
      {"translation_m",
       {r.alignment.T_gt_est.translation().x(), r.alignment.T_gt_est.translation().y(),
        r.alignment.T_gt_est.translation().z()}}};
  j["path_length_m"] = {{"ground_truth", r.gt_path_length_m}, {"estimate", r.est_path_length_m}};
  j["endpoint"] = {{"position_error_m", r.endpoint.position_error_m},
                   {"position_error_percent", r.endpoint.position_error_percent},
                   {"planar_error_m", r.endpoint.planar_error_m},
                   {"planar_error_percent", r.endpoint.planar_error_percent},
                   {"heading_error_deg", r.endpoint.heading_error_deg},
                   {"rotation_error_deg", r.endpoint.rotation_error_deg}};
  j["ate"] = {{"translation_m", statsJson(r.ape.translation)},
              {"rotation_deg", statsJson(r.ape.rotation_deg)}};
  j["rpe"] = {{"delta", a.delta},
              {"delta_unit", a.delta_unit},
              {"all_pairs", a.all_pairs},
              {"translation_m", statsJson(r.rpe.translation)},
              {"rotation_deg", statsJson(r.rpe.rotation_deg)}};
  if (r.kitti) {
    nlohmann::json per_length = nlohmann::json::array();
    for (std::size_t k = 0; k < r.kitti->lengths.size(); ++k)
      per_length.push_back({{"length_m", r.kitti->lengths[k]},
                            {"count", r.kitti->length_count[k]},
                            {"translation_percent", r.kitti->length_translation_percent[k]},
                            {"rotation_deg_per_100m", r.kitti->length_rotation_deg_per_100m[k]}});
    j["kitti"] = {{"translation_percent", r.kitti->translation_percent},
                  {"rotation_deg_per_100m", r.kitti->rotation_deg_per_100m},
                  {"segments", r.kitti->segments.size()},
                  {"per_length", per_length}};
  } else {
    j["kitti"] = nullptr;
  }
  return j;
}

void printStatsRow(const std::string& name, const ErrorStatistics& s, const char* unit) {
  fmt::print("  {:<22} {:>10.4f} {:>10.4f} {:>10.4f} {:>10.4f}  {} ({} values)\n", name, s.rmse,
             s.mean, s.median, s.max, unit, s.count);
}

void printTable(const EvalArgs& a, const LoadedTrajectory& gt, const LoadedTrajectory& est,
                const EvaluationOptions& o, const EvaluationResult& r) {
  fmt::print("ground truth  {} ({}, {} poses)\n", gt.file.string(), toString(gt.format),
             gt.trajectory.size());
  fmt::print("estimate      {} ({}, {} poses)\n", est.file.string(), toString(est.format),
             est.trajectory.size());
  if (o.associate_by_frame_id)
    fmt::print("association   {} pairs by frame id\n", r.num_pairs);
  else
    fmt::print("association   {} pairs by time stamp (max diff {} s, offset {} s)\n", r.num_pairs,
               o.association.max_diff_s, o.association.offset_s);
  fmt::print("alignment     {}", toString(o.alignment));
  if (o.alignment == AlignmentMethod::kNone) fmt::print(" (both relative to their first pose)");
  if (o.alignment == AlignmentMethod::kSim3) fmt::print(" (scale {:.6f})", r.alignment.scale);
  fmt::print("\npath length   {:.3f} m ground truth, {:.3f} m estimate\n\n", r.gt_path_length_m,
             r.est_path_length_m);
  fmt::print(
      "end point     {:.4f} m  ({:.3f} % of the path; in the plane {:.4f} m, {:.3f} %)  heading "
      "{:+.3f} deg  rotation {:.3f} deg\n\n",
      r.endpoint.position_error_m, r.endpoint.position_error_percent, r.endpoint.planar_error_m,
      r.endpoint.planar_error_percent, r.endpoint.heading_error_deg, r.endpoint.rotation_error_deg);
  fmt::print("  {:<22} {:>10} {:>10} {:>10} {:>10}\n", "", "rmse", "mean", "median", "max");
  printStatsRow("ATE translation", r.ape.translation, "m");
  printStatsRow("ATE rotation", r.ape.rotation_deg, "deg");
  const std::string rpe = fmt::format("RPE {} {}", a.delta, a.delta_unit);
  printStatsRow(rpe + " transl.", r.rpe.translation, "m");
  printStatsRow(rpe + " rot.", r.rpe.rotation_deg, "deg");
  if (r.kitti) {
    fmt::print("\nKITTI metric  {:.4f} %  {:.4f} deg/100m  ({} sub-sequences of 100..800 m)\n",
               r.kitti->translation_percent, r.kitti->rotation_deg_per_100m,
               r.kitti->segments.size());
  }
}

void run(const EvalArgs& a, Context& ctx) {
  TrajectoryReadOptions gt_opts;
  gt_opts.format = *parseTrajectoryFormat(a.format);
  gt_opts.kitti_period_s = a.kitti_period_s;
  gt_opts.kitti_times_file = a.gt_times;
  TrajectoryReadOptions est_opts = gt_opts;
  est_opts.kitti_times_file = a.est_times;
  const LoadedTrajectory gt = readTrajectory(a.gt_file, gt_opts);
  const LoadedTrajectory est = readTrajectory(a.est_file, est_opts);
  for (const LoadedTrajectory* t : {&gt, &est})
    if (t->num_duplicates_dropped > 0)
      std::cerr << fmt::format(
          "agrivo: note: {}:{}: dropped {} pose(s) with a repeated time stamp\n", t->file.string(),
          t->first_duplicate_line, t->num_duplicates_dropped);

  EvaluationOptions o;
  o.alignment = *parseAlignmentMethod(a.align);
  o.association.max_diff_s = a.max_diff_s;
  o.association.offset_s = a.offset_s;
  // Two KITTI files without time stamps pair by frame id, anything else by time.
  o.associate_by_frame_id =
      isKitti(gt.format) && isKitti(est.format) && a.gt_times.empty() && a.est_times.empty();
  o.rpe.delta = a.delta;
  o.rpe.unit = a.delta_unit == "m"   ? DeltaUnit::kMeters
               : a.delta_unit == "s" ? DeltaUnit::kSeconds
                                     : DeltaUnit::kFrames;
  o.rpe.all_pairs = a.all_pairs;
  o.kitti_metric = a.kitti;
  if (!o.rpe.Check())
    throw InvalidArgument(
        fmt::format("--delta {} is not valid for unit '{}'", a.delta, a.delta_unit));

  const EvaluationResult r =
      evaluateTrajectories(gt.trajectory, gt.frame_ids, est.trajectory, est.frame_ids, o);
  if (!r.ok) {
    std::cerr << fmt::format("agrivo: error: {} vs {}: {}\n", a.gt_file, a.est_file, r.failure);
    ctx.exit_code = 1;
    return;
  }
  if (a.json)
    std::cout << toJson(a, gt, est, o, r).dump(2) << "\n";
  else
    printTable(a, gt, est, o, r);
  ctx.exit_code = 0;
}

}  // namespace

void addEvalCommand(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Evaluate an estimated trajectory against ground truth: end-point error, ATE, RPE and the "
      "KITTI metric (docs/eval.md).");
  cmd->add_option("GROUND_TRUTH", args->gt_file, "ground-truth trajectory (TUM, KITTI, EuRoC csv)")
      ->required();
  cmd->add_option("ESTIMATE", args->est_file, "estimated trajectory (TUM, KITTI, EuRoC csv)")
      ->required();
  cmd->add_option("--align", args->align,
                  "none: both relative to their first pose; se2: yaw + x,y; se3; sim3 (Umeyama)")
      ->check(CLI::IsMember({"none", "se2", "se3", "sim3"}))
      ->capture_default_str();
  cmd->add_option("--format", args->format, "format of both files")
      ->check(CLI::IsMember({"auto", "tum", "kitti", "kitti-indexed", "euroc"}))
      ->capture_default_str();
  cmd->add_option("--gt-times", args->gt_times,
                  "KITTI ground truth: time stamps (s, one per frame); pairs by time then");
  cmd->add_option("--est-times", args->est_times, "KITTI estimate: time stamps (s, one per frame)");
  cmd->add_option("--kitti-period", args->kitti_period_s,
                  "KITTI without times file: stamp = frame * period (s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--max-diff", args->max_diff_s, "largest time difference of a pair (s)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--offset", args->offset_s, "added to the estimate's time stamps (s)")
      ->capture_default_str();
  cmd->add_option("--delta", args->delta, "RPE pair spacing")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--delta-unit", args->delta_unit, "RPE spacing unit: m (path), s, f (frames)")
      ->check(CLI::IsMember({"m", "s", "f"}))
      ->capture_default_str();
  cmd->add_flag("--all-pairs", args->all_pairs, "RPE: every pose starts a pair (evo's -a)");
  cmd->add_flag("--kitti", args->kitti, "KITTI metric even when the run is shorter than 100 m");
  cmd->add_flag("--json", args->json, "machine-readable output (keys in docs/eval.md)");
  cmd->callback([args, &ctx]() {
    if (args->delta_unit == "f" &&
        args->delta != static_cast<double>(static_cast<long>(args->delta)))
      throw CLI::ValidationError("--delta", "must be a whole number of frames with --delta-unit f");
    run(*args, ctx);
  });
}

}  // namespace agrivo::cli
