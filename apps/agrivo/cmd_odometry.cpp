// agrivo odometry SEQUENCE: runs one of the odometers over a recorded sequence and writes the
// vehicle's pose for every frame (docs/odometry.md).
//
//   pipelines: mono-ground  one camera looking forward and down (seed 000, MonoGroundOdometer)
//              stereo-down  a stereo pair looking down (seed 001, StereoDownOdometer)
//              mono-down    one camera looking down at a fixed, calibrated height (the optical
//                           mouse mode of StereoDownOdometer)
//   auto (default) picks one from the sequence's calibration (the cameras' T_BS).

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <system_error>

#include "agrivo/core/error.h"
#include "agrivo/eval/evaluate.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/io/calibration_io.h"
#include "agrivo/io/files.h"
#include "agrivo/io/mono_ground_config.h"
#include "agrivo/io/sequence.h"
#include "agrivo/io/stereo_down_config.h"
#include "agrivo/io/trajectory_io.h"
#include "agrivo/odometry/mono_ground.h"
#include "agrivo/odometry/stereo_down.h"
#include "commands.h"

namespace agrivo::cli {
namespace {

struct OdometryArgs {
  std::string sequence;
  std::string pipeline = "auto";
  std::string preset = "default";
  std::string config;
  std::string output;
  std::string log;
  std::string calib;
  double rate_hz = 0.0;
  std::size_t max_frames = 0;
  bool dump_config = false;
  bool no_eval = false;
  bool quiet = false;
};

enum class Pipeline { kMonoGround, kStereoDown, kMonoDown };

std::string toString(Pipeline p) {
  switch (p) {
    case Pipeline::kMonoGround: return "mono-ground";
    case Pipeline::kStereoDown: return "stereo-down";
    case Pipeline::kMonoDown: return "mono-down";
  }
  return "?";
}

/// Angle (deg) between a camera's optical axis and straight down, from its T_BS.
double angleFromDownDeg(const SE3d& T_BS) {
  const Eigen::Vector3d axis_B = T_BS.rotation() * Eigen::Vector3d::UnitZ();
  return std::acos(std::clamp(-axis_B.z(), -1.0, 1.0)) * 180.0 / M_PI;
}

/// A camera within this angle of straight down is a "downward" camera.
constexpr double kDownwardMaxDeg = 30.0;

void requireGroundPose(const CameraCalibration& c, const std::string& what) {
  if (!c.has_T_BS || !c.ground_referenced)
    throw InvalidArgument(fmt::format(
        "{} ({}) has no camera pose over the ground: the odometers need T_BS in agrivo's ground "
        "frame (sensor.yaml with body_frame: ground, see docs/conventions.md). Give one with "
        "--calib, or measure it with 'agrivo calibrate ground'.",
        what, c.source.empty() ? std::string("calibration") : c.source.string()));
}

Pipeline choosePipeline(const std::string& name, const SequenceInfo& info) {
  if (info.cameras.empty())
    throw InvalidArgument(
        "the sequence has no camera calibration: give one with --calib (sensor.yaml, OpenCV YAML "
        "or ROS camera_info)");
  if (name == "mono-ground") return Pipeline::kMonoGround;
  if (name == "mono-down") return Pipeline::kMonoDown;
  if (name == "stereo-down") {
    if (!info.stereo())
      throw InvalidArgument(
          "--pipeline stereo-down needs a stereo sequence (cam0 and cam1); this one has one "
          "camera. Use --pipeline mono-down for one downward camera.");
    return Pipeline::kStereoDown;
  }
  // auto
  requireGroundPose(info.cameras[0], "the left camera's calibration");
  const double down = angleFromDownDeg(info.cameras[0].T_BS);
  if (down <= kDownwardMaxDeg) return info.stereo() ? Pipeline::kStereoDown : Pipeline::kMonoDown;
  if (down >= 90.0)
    throw InvalidArgument(fmt::format(
        "the camera looks {:.1f} deg away from straight down, at or above the horizon: it does "
        "not see the ground, so no ground odometer applies (check T_BS)",
        down));
  return Pipeline::kMonoGround;
}

/// One odometer behind a common call, so that the frame loop is the same for every pipeline.
struct Runner {
  std::function<OdometryResult(const Frame&, double* height_m)> step;
  std::string options_yaml;
};

ImageViewU8 view(const cv::Mat& m) {
  return ImageViewU8(m.ptr<std::uint8_t>(), m.cols, m.rows, static_cast<std::ptrdiff_t>(m.step));
}

Runner makeRunner(Pipeline pipeline, const OdometryArgs& a, const SequenceInfo& info) {
  const bool seed = a.preset == "seed";
  Runner r;
  if (pipeline == Pipeline::kMonoGround) {
    MonoGroundOptions o = seed ? MonoGroundOptions::seedPreset() : MonoGroundOptions::defaultPreset();
    if (!a.config.empty()) o = readMonoGroundOptions(a.config, o);
    r.options_yaml = monoGroundOptionsToYaml(o);
    if (a.dump_config) return r;
    const CameraCalibration& c = info.cameras[0];
    requireGroundPose(c, "the camera's calibration");
    auto odo = std::make_shared<MonoGroundOdometer>(c.camera, c.T_BS, o);
    r.step = [odo](const Frame& f, double*) -> OdometryResult {
      return odo->process(view(f.left), f.t_ns);
    };
    return r;
  }
  StereoDownOptions o = seed ? StereoDownOptions::seedPreset() : StereoDownOptions::defaultPreset();
  if (!a.config.empty()) o = readStereoDownOptions(a.config, o);
  r.options_yaml = stereoDownOptionsToYaml(o);
  if (a.dump_config) return r;
  if (pipeline == Pipeline::kStereoDown) {
    if (!info.stereo())
      throw InvalidArgument("the stereo-down pipeline needs a stereo sequence (cam0 and cam1)");
    requireGroundPose(info.cameras[0], "the left camera's calibration");
    requireGroundPose(info.cameras[1], "the right camera's calibration");
    StereoRig rig;
    rig.cam0 = info.cameras[0].camera;
    rig.cam1 = info.cameras[1].camera;
    rig.T_B_S0 = info.cameras[0].T_BS;
    rig.T_B_S1 = info.cameras[1].T_BS;
    auto odo = std::make_shared<StereoDownOdometer>(rig, o);
    r.step = [odo](const Frame& f, double* height_m) -> OdometryResult {
      if (f.right.empty())
        throw IoError(f.left_path.string(), 0, "stereo frame without a right image");
      StereoDownResult res = odo->process(view(f.left), view(f.right), f.t_ns);
      *height_m = res.height_m;
      return res;
    };
    return r;
  }
  const CameraCalibration& c = info.cameras[0];
  requireGroundPose(c, "the camera's calibration");
  auto odo = std::make_shared<StereoDownOdometer>(c.camera, c.T_BS, o);
  r.step = [odo](const Frame& f, double* height_m) -> OdometryResult {
    StereoDownResult res = odo->process(view(f.left), f.t_ns);
    *height_m = res.height_m;
    return res;
  };
  return r;
}

std::string csvEscape(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"') out += '"';
    out += ch == '\n' ? ' ' : ch;
  }
  return out + "\"";
}

void writeLogHeader(std::ofstream& log) {
  log << "frame,t_s,status,x_m,y_m,heading_deg,step_x_m,step_y_m,step_heading_deg,quality,"
         "features_used,features_rejected,keyframe,frames_skipped,time_ms,sigma_x_m,sigma_y_m,"
         "sigma_heading_deg,height_m,message\n";
}

void writeLogRow(std::ofstream& log, const OdometryResult& r, double height_m) {
  const Eigen::Matrix3d& C = r.step_covariance;
  auto sd = [](double v) { return v >= 0.0 ? std::sqrt(v) : std::numeric_limits<double>::quiet_NaN(); };
  log << fmt::format("{},{},{},{:.6f},{:.6f},{:.5f},{:.7f},{:.7f},{:.6f},{:.4f},{},{},{},{},{:.4f},"
                     "{:.3g},{:.3g},{:.3g},{},{}\n",
                     r.frame_index, formatSecondsNs(r.t_ns), toString(r.status), r.pose_W_V.x(),
                     r.pose_W_V.y(), rad2deg(r.pose_W_V.theta()), r.step.x(), r.step.y(),
                     rad2deg(r.step.theta()), r.quality, r.features_used, r.features_rejected,
                     r.keyframe ? 1 : 0, r.frames_skipped, r.time_ms, sd(C(0, 0)), sd(C(1, 1)),
                     rad2deg(sd(C(2, 2))),
                     std::isfinite(height_m) ? fmt::format("{:.5f}", height_m) : std::string(),
                     csvEscape(r.message));
}

int run(const OdometryArgs& a) {
  if (a.preset != "default" && a.preset != "seed")
    throw InvalidArgument("--preset must be 'default' or 'seed'");
  SequenceOptions so;
  so.calib = a.calib;
  so.rate_hz = a.rate_hz;
  const bool dump_only = a.dump_config && a.sequence.empty();
  if (dump_only) {
    // Options only: no sequence needed, the pipeline must be named.
    if (a.pipeline == "auto")
      throw InvalidArgument("--dump-config without a SEQUENCE needs --pipeline");
    SequenceInfo none;
    none.cameras.resize(1);
    const Pipeline p = a.pipeline == "mono-ground" ? Pipeline::kMonoGround
                       : a.pipeline == "mono-down" ? Pipeline::kMonoDown
                                                   : Pipeline::kStereoDown;
    std::cout << makeRunner(p, a, none).options_yaml;
    return 0;
  }
  if (a.sequence.empty()) throw InvalidArgument("a SEQUENCE is required (see --help)");
  so.stereo = a.pipeline != "mono-ground" && a.pipeline != "mono-down";
  std::unique_ptr<Sequence> seq = openSequence(a.sequence, so);
  const SequenceInfo& info = seq->info();
  const Pipeline pipeline = choosePipeline(a.pipeline, info);
  Runner runner = makeRunner(pipeline, a, info);
  if (a.dump_config) {
    std::cout << runner.options_yaml;
    return 0;
  }
  if (a.output.empty()) throw InvalidArgument("-o OUT is required (the trajectory to write)");
  for (const std::string& w : info.warnings) std::cerr << "agrivo: warning: " << w << "\n";
  if (!a.quiet)
    std::cerr << fmt::format("agrivo odometry: {} ({} frames, {}x{}, {:.3g} Hz), pipeline {}, "
                             "preset {}\n",
                             info.root.string(), info.frame_count, info.width, info.height,
                             info.rate_hz, toString(pipeline), a.preset);

  // The log first, then the trajectory: an output that cannot be opened leaves no other
  // behind with only its header (the log is removed again when the trajectory fails).
  std::ofstream log;
  if (!a.log.empty()) {
    log = openForWriting(a.log);
    writeLogHeader(log);
  }
  std::optional<TrajectoryWriter> opened;
  try {
    opened.emplace(a.output);
  } catch (...) {
    if (log.is_open()) {
      log.close();
      std::error_code ec;
      std::filesystem::remove(a.log, ec);
    }
    throw;
  }
  TrajectoryWriter& out = *opened;

  Trajectory estimate;
  std::size_t frames = 0, lost_frames = 0, loss_events = 0, unreadable = 0, keyframes = 0;
  double odo_ms = 0.0, quality_sum = 0.0, distance = 0.0;
  bool was_lost = false;
  const auto t0 = std::chrono::steady_clock::now();
  while (a.max_frames == 0 || frames < a.max_frames) {
    std::optional<Frame> f;
    try {
      f = seq->next();
    } catch (const IoError& e) {
      // The frames before it are kept; the odometer sees the gap in the time stamps.
      std::cerr << "agrivo: warning: skipping an unreadable frame: " << e.what() << "\n";
      ++unreadable;
      continue;
    }
    if (!f) break;
    double height_m = std::numeric_limits<double>::quiet_NaN();
    const OdometryResult r = runner.step(*f, &height_m);
    ++frames;
    odo_ms += r.time_ms;
    quality_sum += r.quality;
    distance += r.step.translation().norm();
    if (r.keyframe) ++keyframes;
    const bool lost = r.status == TrackingStatus::kLost;
    if (lost) {
      ++lost_frames;
      if (!was_lost) {
        ++loss_events;
        if (!a.quiet)
          std::cerr << fmt::format("agrivo: tracking lost at frame {} (t = {} s): {}\n",
                                   f->index, formatSecondsNs(f->t_ns), r.message);
      }
    } else if (was_lost && !a.quiet) {
      std::cerr << fmt::format("agrivo: tracking recovered at frame {}\n", f->index);
    }
    was_lost = lost;
    const StampedPose pose{f->t_ns, r.pose3_W_V};
    out.write(pose);
    estimate.poses.push_back(pose);
    if (log.is_open()) writeLogRow(log, r, height_m);
  }
  out.close();
  if (log.is_open()) {
    log.flush();
    if (!log) throw IoError(a.log, 0, "write failed");
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::cerr << fmt::format(
      "frames {}  tracking losses {} ({} frames lost)  keyframes {}  unreadable {}\n"
      "odometer {:.1f} frames/s ({:.3f} ms/frame)  overall {:.1f} frames/s with decoding\n"
      "mean quality {:.3f}  distance travelled {:.4f} m\n",
      frames, loss_events, lost_frames, keyframes, unreadable,
      odo_ms > 0.0 ? 1000.0 * static_cast<double>(frames) / odo_ms : 0.0,
      frames > 0 ? odo_ms / static_cast<double>(frames) : 0.0,
      wall_s > 0.0 ? static_cast<double>(frames) / wall_s : 0.0,
      frames > 0 ? quality_sum / static_cast<double>(frames) : 0.0, distance);
  if (!estimate.poses.empty()) {
    const SE2d end = SE2d::fromSE3(estimate.poses.back().T_w_b);
    std::cerr << fmt::format("final pose x {:.4f} m  y {:.4f} m  heading {:.3f} deg\n", end.x(),
                             end.y(), rad2deg(end.theta()));
  }
  if (!a.no_eval && info.has_ground_truth && estimate.size() >= 2) {
    try {
      const LoadedTrajectory gt = readTrajectory(info.ground_truth_path);
      const EvaluationResult ev = evaluateTrajectories(gt.trajectory, {}, estimate, {});
      if (ev.ok)
        std::cerr << fmt::format(
            "against the ground truth ({}): end-point error {:.4f} m = {:.3f} % of {:.3f} m "
            "in the plane ({:.4f} m with the height), heading error {:.3f} deg\n",
            info.ground_truth_path.filename().string(), ev.endpoint.planar_error_m,
            ev.endpoint.planar_error_percent, ev.endpoint.gt_path_length_m, ev.endpoint.position_error_m,
            ev.endpoint.heading_error_deg);
      else
        std::cerr << "agrivo: warning: ground truth not evaluated: " << ev.failure << "\n";
    } catch (const Error& e) {
      std::cerr << "agrivo: warning: ground truth not evaluated: " << e.what() << "\n";
    }
  }
  std::cerr << "trajectory written to " << a.output
            << (a.log.empty() ? std::string() : ", per-frame results to " + a.log) << "\n";
  return 0;
}

}  // namespace

void addOdometryCommand(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<OdometryArgs>();
  auto* cmd = app.add_subcommand(
      "odometry",
      "Visual odometry of a recorded sequence: the vehicle's planar pose for every frame");
  cmd->footer(
      "Pipelines:\n"
      "  mono-ground  one camera looking forward and down at flat ground (seed 000)\n"
      "  stereo-down  a stereo pair looking down; distance independent of the ground's height\n"
      "               (seed 001), heading from the images\n"
      "  mono-down    one camera looking down at a fixed, calibrated height (optical mouse)\n"
      "  auto         stereo-down / mono-down for cameras within 30 deg of straight down,\n"
      "               mono-ground for a camera looking forward and down\n"
      "Output: one row per input frame (TUM 't x y z qx qy qz qw' by default, EuRoC for .csv,\n"
      "KITTI for .kitti/.txt): the vehicle's pose in the world frame, which is the vehicle\n"
      "frame at the first image (docs/conventions.md). Rows are flushed as they are computed.\n"
      "A summary goes to stderr (frames, tracking losses, frames per second and, when the\n"
      "sequence has ground truth, the end-point and heading error).\n"
      "Examples:\n"
      "  agrivo simulate mono-straight-tape-0.61m -o /tmp/tape\n"
      "  agrivo odometry /tmp/tape -o /tmp/tape.tum\n"
      "  agrivo odometry /tmp/tape --preset seed -o /tmp/tape_seed.tum --log /tmp/tape_seed.csv\n"
      "  agrivo odometry --pipeline stereo-down --dump-config > stereo.yaml");
  cmd->add_option("SEQUENCE", args->sequence,
                  "sequence folder (ASL/EuRoC, KITTI, image folder) or video file");
  cmd->add_option("--pipeline", args->pipeline, "auto, mono-ground, stereo-down or mono-down")
      ->check(CLI::IsMember({"auto", "mono-ground", "stereo-down", "mono-down"}))
      ->capture_default_str();
  cmd->add_option("--preset", args->preset,
                  "default (agrivo's method) or seed (the paper's method and parameters)")
      ->check(CLI::IsMember({"default", "seed"}))
      ->capture_default_str();
  cmd->add_option("--config", args->config,
                  "YAML file of options overriding the preset's (see --dump-config)")
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", args->output, "trajectory to write (TUM, .csv EuRoC, .kitti)");
  cmd->add_option("--log", args->log,
                  "CSV of per-frame results: status, step, quality, features, covariance, time");
  cmd->add_option("--calib", args->calib,
                  "calibration of the (left) camera, replacing the sequence's (must include T_BS)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--rate", args->rate_hz, "frame rate (Hz) for image folders without stamps")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-frames", args->max_frames, "stop after this many frames (0: all)");
  cmd->add_flag("--dump-config", args->dump_config,
                "print the effective options as YAML and exit");
  cmd->add_flag("--no-eval", args->no_eval, "do not compare with the sequence's ground truth");
  cmd->add_flag("-q,--quiet", args->quiet, "only the final summary on stderr");
  cmd->callback([args, &ctx] { ctx.exit_code = run(*args); });
}

}  // namespace agrivo::cli
