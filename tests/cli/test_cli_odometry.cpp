// agrivo odometry as a user runs it: pipeline choice, presets, config files, outputs, and the
// errors a user meets (no ground pose in the calibration, wrong pipeline, a corrupt frame).
// The odometers' accuracy is measured in tests/odometry_mono and tests/odometry_stereo; here
// only that the command carries their results to the files faithfully.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include "cli_runner.h"

namespace agrivo::test {
namespace {

/// Data rows (not comments) of a text file.
std::vector<std::string> dataRows(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::string> rows;
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != '#') rows.push_back(line);
  return rows;
}

std::vector<double> numbers(const std::string& row) {
  std::istringstream ss(row);
  std::vector<double> v;
  for (double x; ss >> x;) v.push_back(x);
  return v;
}

/// A short simulated drive (0.15 m over the tape floor, 14 frames), rendered once and shared
/// by the tests of this file. CTest runs them as parallel processes: each renders into its own
/// folder and renames it into place, so no test ever sees a half-written sequence.
const std::filesystem::path& tapeSequence() {
  static const std::filesystem::path dir = [] {
    const auto d = std::filesystem::path(AGRIVO_TEST_TMP_DIR) / "cli_odometry_tape";
    if (!std::filesystem::exists(d)) {
      const auto tmp = std::filesystem::path(AGRIVO_TEST_TMP_DIR) /
                       ("cli_odometry_tape.tmp" + std::to_string(::getpid()));
      std::filesystem::remove_all(tmp);
      const CliResult r = runCli("simulate mono-straight-tape-0.15m -o " + quoted(tmp));
      EXPECT_EQ(r.exit_code, 0) << r.err;
      std::error_code ec;
      std::filesystem::rename(tmp, d, ec);  // fails when another process was first: keep theirs
      if (ec) std::filesystem::remove_all(tmp);
    }
    return d;
  }();
  return dir;
}

}  // namespace

TEST(CliOdometry, MonoDriveWritesOneRowPerFrameAndReportsTheError) {
  const auto out = scratchDir("cli_odometry_mono");
  const CliResult r = runCli("odometry " + quoted(tapeSequence()) + " -o " + quoted(out / "est.tum") +
                             " --log " + quoted(out / "est.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("pipeline mono-ground"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("frames 14"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("end-point error"), std::string::npos) << r.err;
  const auto est = dataRows(out / "est.tum");
  const auto gt = dataRows(tapeSequence() / "groundtruth.tum");
  ASSERT_EQ(est.size(), 14u);
  ASSERT_EQ(gt.size(), 14u);
  // Same stamps as the frames; the first pose is the world origin.
  for (std::size_t i = 0; i < est.size(); ++i)
    EXPECT_EQ(est[i].substr(0, est[i].find(' ')), gt[i].substr(0, gt[i].find(' '))) << i;
  const auto first = numbers(est.front());
  ASSERT_EQ(first.size(), 8u);
  EXPECT_EQ(first[1], 0.0);
  EXPECT_EQ(first[2], 0.0);
  // The drive goes 0.143 m forward (x): the estimate must say so to within 1 cm.
  const auto g0 = numbers(gt.front()), g1 = numbers(gt.back()), e1 = numbers(est.back());
  const double gt_dist = std::hypot(g1[1] - g0[1], g1[2] - g0[2]);
  EXPECT_GT(gt_dist, 0.1);
  EXPECT_NEAR(e1[1], gt_dist, 0.01);
  // The per-frame log has a header and one row per frame, with the status.
  const auto log = dataRows(out / "est.csv");
  ASSERT_EQ(log.size(), 15u);
  EXPECT_EQ(log[0].rfind("frame,t_s,status,", 0), 0u);
  EXPECT_NE(log[1].find("initializing"), std::string::npos);
  EXPECT_NE(log[5].find("tracking"), std::string::npos);
}

TEST(CliOdometry, SeedPresetRunsAndDiffersFromDefault) {
  const auto out = scratchDir("cli_odometry_seed");
  const CliResult r = runCli("odometry " + quoted(tapeSequence()) + " --preset seed -q -o " +
                             quoted(out / "seed.tum"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(dataRows(out / "seed.tum").size(), 14u);
  const CliResult d0 = runCli("odometry --pipeline mono-ground --dump-config");
  const CliResult d1 = runCli("odometry --pipeline mono-ground --preset seed --dump-config");
  ASSERT_EQ(d0.exit_code, 0) << d0.err;
  ASSERT_EQ(d1.exit_code, 0) << d1.err;
  EXPECT_NE(d0.out, d1.out);
}

TEST(CliOdometry, DumpedConfigReadsBackUnchanged) {
  const auto dir = scratchDir("cli_odometry_config");
  for (const char* pipeline : {"mono-ground", "stereo-down"}) {
    for (const char* preset : {"default", "seed"}) {
      const std::string base = std::string("odometry --pipeline ") + pipeline + " --preset " + preset;
      const CliResult dump = runCli(base + " --dump-config");
      ASSERT_EQ(dump.exit_code, 0) << dump.err;
      ASSERT_FALSE(dump.out.empty());
      const auto file = dir / (std::string(pipeline) + "_" + preset + ".yaml");
      std::ofstream(file) << dump.out;
      // Read back over the *other* preset: the file alone must restore every option.
      const std::string other = std::string(preset) == "seed" ? "default" : "seed";
      const CliResult again = runCli(std::string("odometry --pipeline ") + pipeline +
                                     " --preset " + other + " --config " + quoted(file) +
                                     " --dump-config");
      ASSERT_EQ(again.exit_code, 0) << again.err;
      EXPECT_EQ(again.out, dump.out) << pipeline << " " << preset;
    }
  }
}

TEST(CliOdometry, UnknownConfigKeyIsAnErrorNamingTheKey) {
  const auto dir = scratchDir("cli_odometry_badkey");
  std::ofstream(dir / "bad.yaml") << "no_such_option: 3\n";
  const CliResult r = runCli("odometry --pipeline mono-ground --config " + quoted(dir / "bad.yaml") +
                             " --dump-config");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no_such_option"), std::string::npos) << r.err;
}

TEST(CliOdometry, UsageErrors) {
  EXPECT_EQ(runCli("odometry " + quoted(tapeSequence()) + " --preset fast -o x.tum").exit_code, 2);
  EXPECT_EQ(runCli("odometry " + quoted(tapeSequence()) + " --pipeline lidar -o x.tum").exit_code, 2);
  const CliResult no_out = runCli("odometry " + quoted(tapeSequence()));
  EXPECT_EQ(no_out.exit_code, 1);
  EXPECT_NE(no_out.err.find("-o"), std::string::npos) << no_out.err;
}

// A log that cannot be written is named with the reason, before any frame is processed.
TEST(CliOdometry, ALogThatCannotBeWrittenSaysWhy) {
  const auto out = scratchDir("cli_odometry_bad_log");
  const CliResult missing = runCli("odometry " + quoted(tapeSequence()) + " -o " + quoted(out / "x.tum") + " --log " +
                                   quoted(out / "no_such_folder" / "log.csv"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find((out / "no_such_folder").string() + ": no such folder"), std::string::npos)
      << missing.err;
  const CliResult folder =
      runCli("odometry " + quoted(tapeSequence()) + " -o " + quoted(out / "y.tum") + " --log " + quoted(out));
  EXPECT_EQ(folder.exit_code, 1);
  EXPECT_NE(folder.err.find("cannot open file for writing: it is a folder"), std::string::npos) << folder.err;
  EXPECT_EQ(folder.err.find("frames 14"), std::string::npos) << "frames were processed: " << folder.err;
  // Neither output is left behind with only its header when the other cannot be opened.
  EXPECT_FALSE(std::filesystem::exists(out / "x.tum"));
  EXPECT_FALSE(std::filesystem::exists(out / "y.tum"));
  const CliResult traj = runCli("odometry " + quoted(tapeSequence()) + " -o " +
                                quoted(out / "no_such_folder" / "z.tum") + " --log " + quoted(out / "z.csv"));
  EXPECT_EQ(traj.exit_code, 1);
  EXPECT_NE(traj.err.find((out / "no_such_folder").string() + ": no such folder"), std::string::npos) << traj.err;
  EXPECT_FALSE(std::filesystem::exists(out / "z.csv"));
}

TEST(CliOdometry, StereoPipelineOnAMonoSequenceIsAClearError) {
  const auto out = scratchDir("cli_odometry_wrong_pipeline");
  const CliResult r = runCli("odometry " + quoted(tapeSequence()) + " --pipeline stereo-down -o " +
                             quoted(out / "x.tum"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("stereo"), std::string::npos) << r.err;
}

TEST(CliOdometry, CalibrationWithoutAGroundPoseIsAClearError) {
  // The real EuRoC cameras' T_BS is relative to the IMU, not to the ground.
  const auto seq = sharedData() / "euroc-v101-still";
  if (!std::filesystem::exists(seq)) GTEST_SKIP() << "no " << seq;
  const auto out = scratchDir("cli_odometry_no_ground");
  const CliResult r = runCli("odometry " + quoted(seq) + " -o " + quoted(out / "x.tum"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("pose over the ground"), std::string::npos) << r.err;
}

TEST(CliOdometry, CorruptFrameIsSkippedAndTheRestKept) {
  const auto dir = scratchDir("cli_odometry_corrupt");
  std::filesystem::copy(tapeSequence(), dir / "seq", std::filesystem::copy_options::recursive);
  std::vector<std::filesystem::path> pngs;
  for (const auto& e : std::filesystem::directory_iterator(dir / "seq" / "cam0" / "data"))
    pngs.push_back(e.path());
  std::sort(pngs.begin(), pngs.end());
  ASSERT_EQ(pngs.size(), 14u);
  std::ofstream(pngs[6], std::ios::trunc) << "not a png";
  const CliResult r = runCli("odometry " + quoted(dir / "seq") + " -o " + quoted(dir / "est.tum"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("unreadable"), std::string::npos) << r.err;
  EXPECT_EQ(dataRows(dir / "est.tum").size(), 13u);
}

TEST(CliOdometry, AutoPicksStereoDownForADownwardPair) {
  const auto dir = scratchDir("cli_odometry_stereo");
  const CliResult sim = runCli("simulate lathe-soil-flat --frames 3 -o " + quoted(dir / "seq"));
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const CliResult r = runCli("odometry " + quoted(dir / "seq") + " -o " + quoted(dir / "est.tum"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("pipeline stereo-down"), std::string::npos) << r.err;
  EXPECT_EQ(dataRows(dir / "est.tum").size(), 3u);
  const CliResult mono = runCli("odometry " + quoted(dir / "seq") + " --pipeline mono-down -q -o " +
                                quoted(dir / "mono.tum"));
  ASSERT_EQ(mono.exit_code, 0) << mono.err;
  EXPECT_EQ(dataRows(dir / "mono.tum").size(), 3u);
}

}  // namespace agrivo::test
