// agrivo info SEQUENCE [--calib FILE] [--rate HZ] [--json]
// Summarises a sequence (ASL/EuRoC, KITTI, image folder, video) or a single calibration file:
// kind, cameras, rate, frames, duration, time-stamp gaps, stereo baseline, ground truth.

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "agrivo/geometry/angles.h"
#include "agrivo/io/calibration_io.h"
#include "agrivo/io/sequence.h"
#include "commands.h"

namespace agrivo::cli {
namespace {
namespace fs = std::filesystem;

struct InfoArgs {
  std::string sequence;    // sequence folder, video or calibration file
  std::string calib;       // calibration file for folders and videos
  double rate_hz = 0.0;    // frame rate for folders without stamps / video override
  bool json = false;       // machine-readable output
  bool mono = false;       // ignore the right camera
  double height_m = 0.0;   // KITTI camera height (0: not given)
  double pitch_deg = 0.0;  // KITTI camera pitch
};

bool isCalibrationFile(const fs::path& p) {
  std::string e = p.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return fs::is_regular_file(p) && (e == ".yaml" || e == ".yml" || e == ".xml" || e == ".json");
}

nlohmann::json cameraJson(const CameraCalibration& c) {
  const Camera& k = c.camera;
  nlohmann::json j;
  j["name"] = c.name;
  j["source"] = c.source.string();
  j["format"] = toString(c.format);
  j["model"] = "pinhole";
  j["distortion_model"] = toString(k.model);
  j["distortion"] = k.distortion;
  j["width"] = k.width;
  j["height"] = k.height;
  j["fx"] = k.fx;
  j["fy"] = k.fy;
  j["cx"] = k.cx;
  j["cy"] = k.cy;
  if (c.rate_hz > 0) j["rate_hz"] = c.rate_hz;
  j["has_T_BS"] = c.has_T_BS;
  if (c.has_T_BS) {
    const Eigen::Matrix4d M = c.T_BS.matrix();
    std::vector<double> rows;
    for (int r = 0; r < 4; ++r)
      for (int col = 0; col < 4; ++col) rows.push_back(M(r, col));
    j["T_BS"] = rows;
    j["ground_referenced"] = c.ground_referenced;
    const Eigen::Vector3d rpy = cameraMountAngles(c.T_BS);
    j["mount_roll_deg"] = rad2deg(rpy.x());
    j["mount_pitch_deg"] = rad2deg(rpy.y());
    j["mount_yaw_deg"] = rad2deg(rpy.z());
    if (c.ground_referenced) j["height_m"] = c.T_BS.translation().z();
  }
  j["warnings"] = c.warnings;
  return j;
}

void printCamera(const std::string& label, const CameraCalibration& c) {
  const Camera& k = c.camera;
  fmt::print("  {}{}  ({}, {})\n", label, c.name.empty() ? "" : " \"" + c.name + "\"",
             toString(c.format), c.source.string());
  fmt::print("    pinhole {}x{}  fx {:.4f}  fy {:.4f}  cx {:.4f}  cy {:.4f}\n", k.width, k.height,
             k.fx, k.fy, k.cx, k.cy);
  if (k.model == DistortionModel::kNone)
    fmt::print("    distortion none\n");
  else
    fmt::print("    distortion {} [{:.9g}]\n", toString(k.model), fmt::join(k.distortion, ", "));
  if (!c.has_T_BS) {
    fmt::print("    mounting unknown (no T_BS)\n");
    return;
  }
  const Eigen::Vector3d rpy = cameraMountAngles(c.T_BS);
  const Eigen::Vector3d t = c.T_BS.translation();
  if (c.ground_referenced)
    fmt::print(
        "    mounting {:.3f} m above the ground, at x {:.3f} y {:.3f} m; "
        "roll {:.2f} pitch {:.2f} (down) yaw {:.2f} deg\n",
        t.z(), t.x(), t.y(), rad2deg(rpy.x()), rad2deg(rpy.y()), rad2deg(rpy.z()));
  else
    fmt::print(
        "    T_BS translation [{:.4f}, {:.4f}, {:.4f}] m in the file's body frame "
        "(not ground-referenced: no height above ground)\n",
        t.x(), t.y(), t.z());
}

std::string formatDt(TimeNs dt) { return fmt::format("{:.3f} ms", static_cast<double>(dt) * 1e-6); }

void runInfo(const InfoArgs& a, Context& ctx) {
  const fs::path path = a.sequence;
  if (isCalibrationFile(path)) {
    const CameraCalibration c = readCameraCalibration(path);
    if (a.json) {
      std::cout << nlohmann::json{{"calibration", cameraJson(c)}}.dump(2) << "\n";
    } else {
      fmt::print("calibration {}\n", path.string());
      printCamera("camera", c);
      for (const std::string& w : c.warnings) fmt::print("  warning: {}\n", w);
    }
    ctx.exit_code = 0;
    return;
  }

  SequenceOptions opt;
  opt.calib = a.calib;
  opt.rate_hz = a.rate_hz;
  opt.stereo = !a.mono;
  if (a.height_m > 0) opt.camera_height_m = a.height_m;
  if (a.pitch_deg != 0) opt.camera_pitch_deg = a.pitch_deg;
  const std::unique_ptr<Sequence> seq = openSequence(path, opt);
  const SequenceInfo& info = seq->info();
  std::optional<double> baseline;
  if (info.stereo())
    baseline = (info.cameras[1].T_BS.translation() - info.cameras[0].T_BS.translation()).norm();

  if (a.json) {
    nlohmann::json j;
    j["path"] = info.root.string();
    j["kind"] = toString(info.kind);
    j["width"] = info.width;
    j["height"] = info.height;
    j["frames"] = info.frame_count;
    j["first_stamp_ns"] = info.first_stamp_ns;
    j["last_stamp_ns"] = info.last_stamp_ns;
    j["duration_s"] = info.durationSeconds();
    j["median_dt_ns"] = info.median_dt_ns;
    j["rate_hz"] = info.rate_hz;
    nlohmann::json gaps = nlohmann::json::array();
    for (const StampGap& g : info.gaps) gaps.push_back({{"index", g.index}, {"dt_ns", g.dt_ns}});
    j["gaps"] = gaps;
    nlohmann::json cams = nlohmann::json::array();
    for (const CameraCalibration& c : info.cameras) cams.push_back(cameraJson(c));
    j["cameras"] = cams;
    j["stereo"] = info.stereo();
    if (baseline) j["baseline_m"] = *baseline;
    j["ground_truth"] = info.has_ground_truth ? nlohmann::json(info.ground_truth_path.string())
                                              : nlohmann::json(nullptr);
    std::vector<std::string> missing;
    for (const fs::path& p : info.missing_images) missing.push_back(p.string());
    j["missing_images"] = missing;
    j["warnings"] = info.warnings;
    std::cout << j.dump(2) << "\n";
    ctx.exit_code = 0;
    return;
  }

  fmt::print("sequence     {} ({})\n", info.root.string(), toString(info.kind));
  fmt::print("images       {}x{}\n", info.width, info.height);
  fmt::print("frames       {}, {:.3f} s, {:.3f} Hz (median step {})\n", info.frame_count,
             info.durationSeconds(), info.rate_hz, formatDt(info.median_dt_ns));
  fmt::print("stamps       {} .. {} s\n", formatSecondsNs(info.first_stamp_ns),
             formatSecondsNs(info.last_stamp_ns));
  if (info.gaps.empty()) {
    fmt::print("gaps         none (no step > 1.5 x median)\n");
  } else {
    fmt::print("gaps         {} step(s) > 1.5 x median:", info.gaps.size());
    const std::size_t shown = std::min<std::size_t>(info.gaps.size(), 10);
    for (std::size_t i = 0; i < shown; ++i)
      fmt::print(" frame {} (+{})", info.gaps[i].index, formatDt(info.gaps[i].dt_ns));
    fmt::print("{}\n", info.gaps.size() > shown ? " ..." : "");
  }
  if (info.cameras.empty()) {
    fmt::print("cameras      none (no calibration; give --calib FILE)\n");
  } else {
    fmt::print("cameras      {}{}\n", info.cameras.size(),
               info.stereo() ? " (stereo: left, right)" : " (mono)");
    for (std::size_t i = 0; i < info.cameras.size(); ++i)
      printCamera(info.stereo() ? (i == 0 ? "left" : "right") : "camera", info.cameras[i]);
  }
  if (baseline) fmt::print("baseline     {:.4f} m\n", *baseline);
  fmt::print("ground truth {}\n", info.has_ground_truth ? info.ground_truth_path.string() : "none");
  if (!info.missing_images.empty())
    fmt::print("missing      {} image(s), first {}\n", info.missing_images.size(),
               info.missing_images.front().string());
  for (const std::string& w : info.warnings) fmt::print("warning      {}\n", w);
  ctx.exit_code = 0;
}

}  // namespace

void addInfoCommand(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "info",
      "Summarise a sequence (ASL/EuRoC or KITTI folder, image folder, video) or a calibration "
      "file:\n"
      "cameras, rate, frames, duration, time-stamp gaps, stereo baseline, ground truth.");
  cmd->add_option("SEQUENCE", args->sequence, "sequence folder, video file or calibration file")
      ->required();
  cmd->add_option("--calib", args->calib,
                  "calibration file (folders and videos; replaces an ASL/KITTI left camera)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--rate", args->rate_hz,
                  "frame rate (Hz) for image folders; overrides a video's fps")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--height", args->height_m, "KITTI: camera height above the road (m)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--pitch", args->pitch_deg, "KITTI: camera pitch below the horizon (deg)");
  cmd->add_flag("--mono", args->mono, "ignore the right camera");
  cmd->add_flag("--json", args->json, "print JSON instead of text");
  cmd->callback([args, &ctx] { runInfo(*args, ctx); });
}

}  // namespace agrivo::cli
