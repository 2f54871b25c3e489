#include <gtest/gtest.h>

#include <fstream>

#include "agrivo/core/error.h"
#include "agrivo/io/trajectory_io.h"
#include "eval_test_util.h"
#include "test_paths.h"

namespace agrivo {
namespace {

std::filesystem::path writeText(const std::filesystem::path& dir, const std::string& name,
                                const std::string& text) {
  const auto p = dir / name;
  std::ofstream(p) << text;
  return p;
}

/// Expects readTrajectory to throw an IoError at `line` whose message contains `what`.
void expectIoError(const std::filesystem::path& p, int line, const std::string& what,
                   const TrajectoryReadOptions& o = {}) {
  try {
    readTrajectory(p, o);
    ADD_FAILURE() << "no error for " << p;
  } catch (const IoError& e) {
    EXPECT_EQ(e.file(), p.string());
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(e.message().find(what), std::string::npos) << e.what();
  }
}

void expectSame(const Trajectory& a, const Trajectory& b, bool stamps = true) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (stamps) {
      EXPECT_EQ(a[i].t_ns, b[i].t_ns);
    }
    EXPECT_LT((a[i].T_w_b.translation() - b[i].T_w_b.translation()).norm(), 1e-12);
    EXPECT_LT(a[i].T_w_b.quaternion().angularDistance(b[i].T_w_b.quaternion()), 1e-9);
  }
}

Trajectory sample() {
  Trajectory t = test::makeDrive(20, 1.3, 0.2, 30.0, 1403715273262142976);
  t.poses[3].T_w_b = SE3d::fromRollPitchYaw(0.3, -0.2, 2.5, Eigen::Vector3d(1e3, -0.5, 7));
  return t;
}

TEST(TrajectoryIo, RoundTripTumKeepsNanoseconds) {
  const auto dir = test::scratchDir("trajio_tum");
  const Trajectory t = sample();
  writeTrajectory(dir / "a.tum", t, TrajectoryFormat::kTum);
  const LoadedTrajectory r = readTrajectory(dir / "a.tum");
  EXPECT_EQ(r.format, TrajectoryFormat::kTum);
  expectSame(t, r.trajectory);
  std::ifstream in(dir / "a.tum");
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  EXPECT_EQ(first.substr(0, 20), "1403715273.262142976");
}

TEST(TrajectoryIo, StreamingWriterKeepsEveryRowWrittenSoFar) {
  const auto dir = test::scratchDir("trajio_stream");
  const Trajectory t = sample();
  TrajectoryWriter out(dir / "s.tum");
  EXPECT_EQ(out.format(), TrajectoryFormat::kTum);
  for (std::size_t i = 0; i < 5; ++i) out.write(t[i]);
  // Not closed yet (as in a run that is killed now): the five rows are already on disk.
  const LoadedTrajectory partial = readTrajectory(dir / "s.tum");
  ASSERT_EQ(partial.trajectory.size(), 5u);
  for (std::size_t i = 5; i < t.size(); ++i) out.write(t[i]);
  out.close();
  EXPECT_EQ(out.rows(), t.size());
  expectSame(t, readTrajectory(dir / "s.tum").trajectory);
  EXPECT_THROW(out.write(t[0]), InvalidArgument);
  // An output that cannot be opened names the folder and why.
  auto openError = [](const std::filesystem::path& file) {
    try {
      TrajectoryWriter w(file);
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string missing = openError(dir / "no_such_dir" / "x.tum");
  EXPECT_NE(missing.find((dir / "no_such_dir").string() + ": no such folder"), std::string::npos) << missing;
  { std::ofstream file(dir / "a_file"); }
  const std::string under_a_file = openError(dir / "a_file" / "x.tum");
  EXPECT_NE(under_a_file.find((dir / "a_file").string() + " is not a folder"), std::string::npos) << under_a_file;
}

TEST(TrajectoryIo, RoundTripEurocAndKitti) {
  const auto dir = test::scratchDir("trajio_rt");
  const Trajectory t = sample();
  writeTrajectory(dir / "a.csv", t, TrajectoryFormat::kEuroc);
  const LoadedTrajectory e = readTrajectory(dir / "a.csv");
  EXPECT_EQ(e.format, TrajectoryFormat::kEuroc);
  expectSame(t, e.trajectory);

  writeTrajectory(dir / "k.txt", t, TrajectoryFormat::kKitti);
  const LoadedTrajectory k = readTrajectory(dir / "k.txt");
  EXPECT_EQ(k.format, TrajectoryFormat::kKitti);
  EXPECT_FALSE(k.has_time_stamps);
  expectSame(t, k.trajectory, false);
  EXPECT_EQ(k.trajectory[2].t_ns, 200'000'000);  // frame 2 * 0.1 s

  const std::vector<std::int64_t> ids{3,  4,  5,  9,  10, 11, 12, 13, 14, 15,
                                      16, 17, 18, 19, 20, 21, 22, 23, 24, 40};
  writeTrajectory(dir / "ki.txt", t, TrajectoryFormat::kKittiIndexed, ids);
  const LoadedTrajectory ki = readTrajectory(dir / "ki.txt");
  EXPECT_EQ(ki.format, TrajectoryFormat::kKittiIndexed);
  EXPECT_EQ(ki.frame_ids, ids);
  expectSame(t, ki.trajectory, false);
  EXPECT_EQ(ki.trajectory[3].t_ns, 900'000'000);
}

TEST(TrajectoryIo, KittiTimesFile) {
  const auto dir = test::scratchDir("trajio_times");
  const Trajectory t = sample();
  writeTrajectory(dir / "k.txt", t, TrajectoryFormat::kKitti);
  std::string times;
  for (std::size_t i = 0; i < t.size(); ++i) times += formatSecondsNs(t[i].t_ns) + "\n";
  TrajectoryReadOptions o;
  o.kitti_times_file = writeText(dir, "times.txt", times);
  const LoadedTrajectory k = readTrajectory(dir / "k.txt", o);
  EXPECT_TRUE(k.has_time_stamps);
  expectSame(t, k.trajectory);
  o.kitti_times_file = writeText(dir, "short.txt", "0\n0.1\n");
  EXPECT_THROW(readTrajectory(dir / "k.txt", o), IoError);
  o.kitti_times_file = writeText(dir, "bad.txt", "0\n0.1\n0.1\n");
  try {
    readTrajectory(dir / "k.txt", o);
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.file(), (dir / "bad.txt").string());
  }
}

TEST(TrajectoryIo, ExplicitFormatOverridesDetection) {
  const auto dir = test::scratchDir("trajio_override");
  const auto p = writeText(dir, "a.txt", "1 0 0 0 0 0 0 1\n2 1 0 0 0 0 0 1\n");
  TrajectoryReadOptions o;
  o.format = TrajectoryFormat::kKitti;
  expectIoError(p, 1, "expected 12 columns", o);
  o.format = TrajectoryFormat::kTum;
  EXPECT_EQ(readTrajectory(p, o).trajectory.size(), 2u);
  EXPECT_EQ(parseTrajectoryFormat("kitti-indexed"), TrajectoryFormat::kKittiIndexed);
  EXPECT_FALSE(parseTrajectoryFormat("bag").has_value());
}

TEST(TrajectoryIo, BadFilesNameFileAndLine) {
  const auto dir = test::scratchDir("trajio_bad");
  const std::string ok = "# comment\n1.0 0 0 0 0 0 0 1\n";
  expectIoError(writeText(dir, "cols.tum", ok + "2.0 0 0 0 0 0 1\n"), 3, "expected 8 columns");
  expectIoError(writeText(dir, "num.tum", ok + "2.0 0 x 0 0 0 0 1\n"), 3, "not a number");
  expectIoError(writeText(dir, "nan.tum", ok + "2.0 0 nan 0 0 0 0 1\n"), 3, "not finite");
  expectIoError(writeText(dir, "zero.tum", ok + "2.0 0 0 0 0 0 0 0\n"), 3, "zero quaternion");
  expectIoError(writeText(dir, "unit.tum", ok + "2.0 0 0 0 0 0 0 1.5\n"), 3, "unit quaternion");
  expectIoError(writeText(dir, "time.tum", ok + "\n0.5 0 0 0 0 0 0 1\n"), 4, "not increasing");
  const auto dup = writeText(dir, "dup.tum", ok + "1.0 5 0 0 0 0 0 1\n2.0 0 0 0 0 0 0 1\n");
  const LoadedTrajectory d = readTrajectory(dup);
  EXPECT_EQ(d.trajectory.size(), 2u);
  EXPECT_EQ(d.num_duplicates_dropped, 1u);
  EXPECT_EQ(d.first_duplicate_line, 3);
  EXPECT_EQ(d.trajectory[0].T_w_b.translation().x(), 0.0);  // the first one is kept
  TrajectoryReadOptions strict;
  strict.drop_duplicate_stamps = false;
  expectIoError(dup, 3, "not increasing", strict);
  expectIoError(writeText(dir, "empty.tum", "# nothing\n"), 0, "no poses");
  expectIoError(dir / "missing.tum", 0, "cannot open");
  expectIoError(writeText(dir, "rot.txt", "1 0 0 0 0 1 0 0 0 0 2 0\n"), 1, "rotation matrix");
  expectIoError(writeText(dir, "ids.txt", "5 1 0 0 0 0 1 0 0 0 0 1 0\n5 1 0 0 0 0 1 0 0 0 0 1 0\n"),
                2, "frame ids are not increasing");
  expectIoError(writeText(dir, "cols.txt", "1 2 3 4 5\n"), 1, "cannot tell");
  expectIoError(writeText(dir, "e.csv", "#t,x\n100,0,0,0,1,0,0,0\n50,0,0,0,1,0,0,0\n"), 3,
                "not increasing");
  expectIoError(writeText(dir, "f.csv", "100.5,0,0,0,1,0,0,0\n"), 1, "integer time stamp");
}

TEST(TrajectoryIo, RealFilesParse) {
  const auto evo = test::sharedData() / "evo";
  const LoadedTrajectory kitti = readTrajectory(evo / "KITTI_00_gt.txt");
  EXPECT_EQ(kitti.format, TrajectoryFormat::kKitti);
  EXPECT_EQ(kitti.trajectory.size(), 4541u);
  TrajectoryReadOptions o;
  o.kitti_times_file = evo / "KITTI_00_gt_times.txt";
  const LoadedTrajectory timed = readTrajectory(evo / "KITTI_00_gt.txt", o);
  EXPECT_EQ(timed.trajectory[1].t_ns, 103'735'900);

  const LoadedTrajectory euroc = readTrajectory(evo / "V102_groundtruth.csv");
  EXPECT_EQ(euroc.format, TrajectoryFormat::kEuroc);
  EXPECT_EQ(euroc.trajectory.size(), 16702u);
  EXPECT_EQ(euroc.trajectory[0].t_ns, 1403715524907143168);
  // First line: q_RS_w 0.161996, q_RS_x 0.789985 (w first in EuRoC).
  EXPECT_NEAR(euroc.trajectory[0].T_w_b.quaternion().w(), 0.161996, 1e-5);
  EXPECT_NEAR(euroc.trajectory[0].T_w_b.quaternion().x(), 0.789985, 1e-5);

  const LoadedTrajectory tum = readTrajectory(evo / "fr2_desk_groundtruth.txt");
  EXPECT_EQ(tum.format, TrajectoryFormat::kTum);
  EXPECT_GT(tum.trajectory.size(), 20000u);
  EXPECT_EQ(tum.first_duplicate_line, 10863);  // a repeated stamp in the real file

  const LoadedTrajectory v102 = readTrajectory(evo / "V102.txt");  // seconds with exponents
  EXPECT_EQ(v102.format, TrajectoryFormat::kTum);
  EXPECT_NEAR(static_cast<double>(v102.trajectory[0].t_ns), 1.403715529112143517e18, 512.0);
}

}  // namespace
}  // namespace agrivo
