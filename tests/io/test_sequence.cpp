// Image sequences: the real EuRoC folder, synthetic ASL folders with faults, a synthetic
// KITTI folder, plain image folders and a small video.

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/io/sequence.h"
#include "io/io_test_util.h"
#include "test_paths.h"

namespace agrivo {
namespace {
namespace fs = std::filesystem;

using test::expectIoError;
using test::writeFile;

// A gray test image whose pixel (0, 0) holds the frame number.
cv::Mat testImage(int w, int h, int k, int channels = 1) {
  cv::Mat img(h, w, CV_8UC(channels));
  cv::randu(img, 0, 255);
  img.at<uchar>(0, 0) = static_cast<uchar>(k);  // first channel of pixel (0, 0)
  if (channels == 3) img.at<cv::Vec3b>(0, 0) = cv::Vec3b(uchar(k), uchar(k), uchar(k));
  return img;
}

CameraCalibration testCalibration(int w, int h) {
  CameraCalibration c;
  c.name = "synthetic";
  c.camera.width = w;
  c.camera.height = h;
  c.camera.fx = c.camera.fy = 100.0;
  c.camera.cx = w / 2.0;
  c.camera.cy = h / 2.0;
  c.camera.model = DistortionModel::kRadTan;
  c.camera.distortion = {0.0, 0.0, 0.0, 0.0};
  c.rate_hz = 20.0;
  c.has_T_BS = true;
  return c;
}

constexpr TimeNs kT0 = 1'600'000'000'000'000'000;
constexpr TimeNs kDt = 50'000'000;  // 20 Hz

// An ASL folder root/mav0/camK with n frames of w x h at 20 Hz.
fs::path makeAsl(const fs::path& root, int n, bool stereo, int w = 64, int h = 48) {
  for (int cam = 0; cam < (stereo ? 2 : 1); ++cam) {
    const fs::path dir = root / "mav0" / ("cam" + std::to_string(cam));
    fs::create_directories(dir / "data");
    std::string csv = "#timestamp [ns],filename\n";
    for (int i = 0; i < n; ++i) {
      const TimeNs t = kT0 + i * kDt;
      csv += std::to_string(t) + "," + std::to_string(t) + ".png\n";
      cv::imwrite((dir / "data" / (std::to_string(t) + ".png")).string(), testImage(w, h, i));
    }
    writeFile(dir / "data.csv", csv);
    CameraCalibration c = testCalibration(w, h);
    if (cam == 1) c.T_BS = SE3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.11, 0, 0));
    writeSensorYaml(dir / "sensor.yaml", c);
  }
  return root;
}

std::vector<Frame> readAll(Sequence& seq) {
  std::vector<Frame> out;
  while (std::optional<Frame> f = seq.next()) out.push_back(std::move(*f));
  return out;
}

// ---- real EuRoC --------------------------------------------------------------------------------

TEST(Sequence, RealEurocFolder) {
  const fs::path root = test::sharedData() / "euroc-v101-still";
  ASSERT_EQ(detectSequenceKind(root), SequenceKind::kAsl);
  const std::unique_ptr<Sequence> seq = openSequence(root);
  const SequenceInfo& info = seq->info();
  EXPECT_EQ(info.kind, SequenceKind::kAsl);
  ASSERT_EQ(info.cameras.size(), 2u);
  EXPECT_TRUE(info.stereo());
  EXPECT_EQ(info.width, 752);
  EXPECT_EQ(info.height, 480);
  EXPECT_EQ(info.frame_count, 20u);
  EXPECT_EQ(info.first_stamp_ns, 1403715273262142976);
  EXPECT_NEAR(info.durationSeconds(), 0.95, 1e-6);
  EXPECT_NEAR(info.rate_hz, 20.0, 0.01);
  EXPECT_TRUE(info.gaps.empty());
  EXPECT_TRUE(info.missing_images.empty());
  EXPECT_DOUBLE_EQ(info.cameras[0].camera.fx, 458.654);
  EXPECT_DOUBLE_EQ(info.cameras[1].camera.fx, 457.587);
  EXPECT_NEAR((info.cameras[1].T_BS.translation() - info.cameras[0].T_BS.translation()).norm(),
              0.110, 0.001);
  // Upstream's state_groundtruth_estimate0 is omitted; the TUM file beside it is found.
  EXPECT_TRUE(info.has_ground_truth);
  EXPECT_EQ(info.ground_truth_path.filename(), "groundtruth_tum_first20.txt");

  // Stamps as in data.csv, all frames decoded as 8-bit gray.
  std::ifstream csv(root / "mav0/cam0/data.csv");
  std::string line;
  std::getline(csv, line);
  std::vector<TimeNs> stamps;
  while (std::getline(csv, line)) stamps.push_back(std::stoll(line.substr(0, line.find(','))));
  const std::vector<Frame> frames = readAll(*seq);
  ASSERT_EQ(frames.size(), 20u);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].index, i);
    EXPECT_EQ(frames[i].t_ns, stamps[i]);
    EXPECT_EQ(frames[i].left.type(), CV_8UC1);
    EXPECT_EQ(frames[i].right.type(), CV_8UC1);
    EXPECT_EQ(frames[i].left.cols, 752);
    EXPECT_EQ(frames[i].right.rows, 480);
    EXPECT_EQ(frames[i].left_path.filename(), std::to_string(stamps[i]) + ".png");
  }
  EXPECT_FALSE(seq->next().has_value());  // stays at the end
}

TEST(Sequence, RealEurocMonoThroughMav0AndCalibOverride) {
  SequenceOptions opt;
  opt.stereo = false;
  const std::unique_ptr<Sequence> seq =
      openSequence(test::sharedData() / "euroc-v101-still/mav0/", opt);
  EXPECT_EQ(seq->info().cameras.size(), 1u);
  const std::optional<Frame> f = seq->next();
  ASSERT_TRUE(f);
  EXPECT_TRUE(f->right.empty());
  // A calibration of another size is refused.
  const fs::path dir = test::scratchDir("seq_calib_override");
  writeSensorYaml(dir / "other.yaml", testCalibration(640, 480));
  opt.calib = dir / "other.yaml";
  expectIoError([&] { openSequence(test::sharedData() / "euroc-v101-still", opt); },
                {"other.yaml", "640x480", "752x480"});
}

// ---- synthetic ASL -----------------------------------------------------------------------------

TEST(Sequence, SyntheticAslStereo) {
  const fs::path root = makeAsl(test::scratchDir("seq_asl_ok"), 7, true);
  SequenceOptions opt;
  opt.prefetch = 2;
  const std::unique_ptr<Sequence> seq = openSequence(root, opt);
  EXPECT_EQ(seq->info().frame_count, 7u);
  EXPECT_FALSE(seq->info().has_ground_truth);
  EXPECT_EQ(seq->info().median_dt_ns, kDt);
  const std::vector<Frame> frames = readAll(*seq);
  ASSERT_EQ(frames.size(), 7u);
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(frames[i].t_ns, kT0 + i * kDt);
    EXPECT_EQ(frames[i].left.at<uchar>(0, 0), i);  // order preserved
    EXPECT_EQ(frames[i].right.at<uchar>(0, 0), i);
  }
}

TEST(Sequence, AslGapsAndGroundTruth) {
  const fs::path root = makeAsl(test::scratchDir("seq_asl_gap"), 6, false);
  // Drop frame 3 from the list: one step of 2 x dt.
  std::string csv = "#timestamp [ns],filename\n";
  for (int i : {0, 1, 2, 4, 5})
    csv += std::to_string(kT0 + i * kDt) + "," + std::to_string(kT0 + i * kDt) + ".png\n";
  writeFile(root / "mav0/cam0/data.csv", csv);
  writeFile(root / "mav0/state_groundtruth_estimate0/data.csv",
            "#timestamp,p_x,p_y,p_z,q_w,q_x,q_y,q_z\n1600000000000000000,0,0,0,1,0,0,0\n");
  const std::unique_ptr<Sequence> seq = openSequence(root);
  const SequenceInfo& info = seq->info();
  EXPECT_EQ(info.frame_count, 5u);
  ASSERT_EQ(info.gaps.size(), 1u);
  EXPECT_EQ(info.gaps[0].index, 3u);
  EXPECT_EQ(info.gaps[0].dt_ns, 2 * kDt);
  EXPECT_TRUE(info.has_ground_truth);
  EXPECT_EQ(info.ground_truth_path.parent_path().filename(), "state_groundtruth_estimate0");
}

TEST(Sequence, AslBadRow) {
  const fs::path root = makeAsl(test::scratchDir("seq_asl_badrow"), 4, false);
  writeFile(root / "mav0/cam0/data.csv", "#timestamp [ns],filename\n" + std::to_string(kT0) + "," +
                                             std::to_string(kT0) + ".png\nhello,world.png\n");
  expectIoError([&] { openSequence(root); }, {"cam0/data.csv:3", "hello,world.png"});
}

TEST(Sequence, AslTruncatedCsv) {
  const fs::path root = makeAsl(test::scratchDir("seq_asl_trunc"), 4, false);
  // The file ends in the middle of the third row's time stamp.
  std::string csv = "#timestamp [ns],filename\n";
  for (int i = 0; i < 2; ++i)
    csv += std::to_string(kT0 + i * kDt) + "," + std::to_string(kT0 + i * kDt) + ".png\n";
  csv += std::to_string(kT0 + 2 * kDt).substr(0, 9);
  writeFile(root / "mav0/cam0/data.csv", csv);
  expectIoError([&] { openSequence(root); },
                {"data.csv:4", "expected '<timestamp [ns]>,<filename>'"});

  // Cut inside the file name: the row parses, the image is missing and reported by next().
  csv = "#timestamp [ns],filename\n";
  for (int i = 0; i < 2; ++i)
    csv += std::to_string(kT0 + i * kDt) + "," + std::to_string(kT0 + i * kDt) + ".png\n";
  csv += std::to_string(kT0 + 2 * kDt) + ",16000";
  writeFile(root / "mav0/cam0/data.csv", csv);
  const std::unique_ptr<Sequence> seq = openSequence(root);
  EXPECT_EQ(seq->info().missing_images.size(), 1u);
  EXPECT_TRUE(seq->next());
  EXPECT_TRUE(seq->next());
  expectIoError([&] { seq->next(); }, {"16000", "not found"});
  EXPECT_FALSE(seq->next());
}

TEST(Sequence, AslMissingAndCorruptImages) {
  const fs::path root = makeAsl(test::scratchDir("seq_asl_missing"), 6, false);
  fs::remove(root / "mav0/cam0/data" / (std::to_string(kT0 + 2 * kDt) + ".png"));
  writeFile(root / "mav0/cam0/data" / (std::to_string(kT0 + 4 * kDt) + ".png"), "not a png at all");
  const std::unique_ptr<Sequence> seq = openSequence(root);
  ASSERT_EQ(seq->info().missing_images.size(), 1u);
  EXPECT_FALSE(seq->info().warnings.empty());
  std::vector<std::size_t> good, bad;
  for (;;) {
    try {
      std::optional<Frame> f = seq->next();
      if (!f) break;
      good.push_back(f->index);
    } catch (const IoError& e) {
      bad.push_back(good.size() + bad.size());
      EXPECT_NE(e.file().find(".png"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(good, (std::vector<std::size_t>{0, 1, 3, 5}));
  EXPECT_EQ(bad, (std::vector<std::size_t>{2, 4}));
}

TEST(Sequence, AslNonIncreasingStamps) {
  const fs::path root = makeAsl(test::scratchDir("seq_asl_order"), 4, false);
  std::string csv = "#timestamp [ns],filename\n";
  for (int i : {0, 1, 1, 3})
    csv += std::to_string(kT0 + i * kDt) + "," + std::to_string(kT0 + i * kDt) + ".png\n";
  writeFile(root / "mav0/cam0/data.csv", csv);
  expectIoError([&] { openSequence(root); }, {"cam0/data.csv:4", "not later", "line 3"});
}

TEST(Sequence, AslStereoStampMismatch) {
  const fs::path root = makeAsl(test::scratchDir("seq_asl_stereo"), 4, true);
  std::string csv = "#timestamp [ns],filename\n";
  for (int i = 0; i < 4; ++i) {
    const TimeNs t = kT0 + i * kDt + (i == 2 ? 1000 : 0);
    csv += std::to_string(t) + "," + std::to_string(kT0 + i * kDt) + ".png\n";
  }
  writeFile(root / "mav0/cam1/data.csv", csv);
  expectIoError([&] { openSequence(root); }, {"cam1/data.csv:4", "does not match", "1000 ns"});
  SequenceOptions opt;
  opt.max_stereo_offset_ns = 2000;
  EXPECT_EQ(openSequence(root, opt)->info().cameras.size(), 2u);
  opt.stereo = false;
  EXPECT_EQ(openSequence(root, opt)->info().cameras.size(), 1u);

  // One row fewer in cam1.
  csv = "#timestamp [ns],filename\n";
  for (int i = 0; i < 3; ++i)
    csv += std::to_string(kT0 + i * kDt) + "," + std::to_string(kT0 + i * kDt) + ".png\n";
  writeFile(root / "mav0/cam1/data.csv", csv);
  expectIoError([&] { openSequence(root); }, {"cam1/data.csv", "3 frames", "cam0 4"});
}

TEST(Sequence, AslImageSizeMismatch) {
  const fs::path root = makeAsl(test::scratchDir("seq_asl_size"), 3, false);
  writeSensorYaml(root / "mav0/cam0/sensor.yaml", testCalibration(80, 60));
  expectIoError([&] { openSequence(root); }, {"sensor.yaml", "80x60", "64x48"});
  // A later frame of another size is reported when it is reached.
  const fs::path root2 = makeAsl(test::scratchDir("seq_asl_size2"), 3, false);
  cv::imwrite((root2 / "mav0/cam0/data" / (std::to_string(kT0 + 2 * kDt) + ".png")).string(),
              testImage(32, 24, 2));
  const std::unique_ptr<Sequence> seq = openSequence(root2);
  EXPECT_TRUE(seq->next());
  EXPECT_TRUE(seq->next());
  expectIoError([&] { seq->next(); }, {"32x24", "64x48"});
}

TEST(Sequence, AslMissingCalibration) {
  const fs::path root = makeAsl(test::scratchDir("seq_asl_nocalib"), 3, false);
  fs::remove(root / "mav0/cam0/sensor.yaml");
  expectIoError([&] { openSequence(root); }, {"sensor.yaml", "missing camera calibration"});
}

TEST(Sequence, DestructorStopsReaderEarly) {
  const fs::path root = makeAsl(test::scratchDir("seq_asl_stop"), 30, true);
  for (std::size_t prefetch : {1u, 4u}) {
    SequenceOptions opt;
    opt.prefetch = prefetch;
    std::unique_ptr<Sequence> seq = openSequence(root, opt);
    ASSERT_TRUE(seq->next());
    seq.reset();  // must join the reader thread without hanging
  }
  std::unique_ptr<Sequence> never_started = openSequence(root);
  never_started.reset();
}

TEST(Sequence, BadOptionsAndPaths) {
  SequenceOptions opt;
  opt.prefetch = 0;
  EXPECT_THROW(openSequence(test::sharedData() / "euroc-v101-still", opt), InvalidArgument);
  expectIoError([&] { openSequence(test::scratchDir("seq_empty")); },
                {"seq_empty", "unknown sequence layout"});
  expectIoError([&] { openSequence("/no/such/sequence"); }, {"/no/such/sequence"});
}

// ---- KITTI ---------------------------------------------------------------------------------

// dataset/sequences/00 with KITTI 00's calibration, 5 stereo frames and dataset/poses/00.txt.
fs::path makeKitti(const fs::path& dir, int n, int w, int h) {
  const fs::path seq = dir / "dataset/sequences/00";
  fs::create_directories(seq / "image_0");
  fs::create_directories(seq / "image_1");
  std::string times;
  for (int i = 0; i < n; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    cv::imwrite((seq / "image_0" / name).string(), testImage(w, h, i));
    cv::imwrite((seq / "image_1" / name).string(), testImage(w, h, 100 + i));
    char t[32];
    std::snprintf(t, sizeof(t), "%e\n", i * 0.1036);
    times += t;
  }
  writeFile(seq / "times.txt", times);
  writeFile(seq / "calib.txt",
            "P0: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 0.000000000000e+00 "
            "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 "
            "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 0.000000000000e+00\n"
            "P1: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 -3.861448000000e+02 "
            "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 "
            "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 0.000000000000e+00\n"
            "P2: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 4.538225000000e+01 "
            "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 -1.130887000000e-01 "
            "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 3.779761000000e-03\n"
            "P3: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 -3.372877000000e+02 "
            "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 2.369057000000e+00 "
            "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 4.915215000000e-03\n");
  writeFile(dir / "dataset/poses/00.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n");
  return seq;
}

TEST(Sequence, SyntheticKitti) {
  const fs::path seq_dir = makeKitti(test::scratchDir("seq_kitti"), 5, 124, 38);
  writeFile(seq_dir / "kitti_extrinsics.yaml", "height_m: 1.65\npitch_deg: 1.0\nroll_deg: 0.0\n");
  ASSERT_EQ(detectSequenceKind(seq_dir), SequenceKind::kKitti);
  const std::unique_ptr<Sequence> seq = openSequence(seq_dir);
  const SequenceInfo& info = seq->info();
  EXPECT_EQ(info.kind, SequenceKind::kKitti);
  EXPECT_EQ(info.frame_count, 5u);
  EXPECT_EQ(info.width, 124);
  EXPECT_EQ(info.height, 38);
  ASSERT_EQ(info.cameras.size(), 2u);
  const CameraCalibration& left = info.cameras[0];
  EXPECT_DOUBLE_EQ(left.camera.fx, 718.856);
  EXPECT_DOUBLE_EQ(left.camera.cx, 607.1928);
  EXPECT_DOUBLE_EQ(left.camera.cy, 185.2157);
  EXPECT_EQ(left.camera.model, DistortionModel::kNone);
  EXPECT_TRUE(left.ground_referenced);
  EXPECT_DOUBLE_EQ(left.T_BS.translation().z(), 1.65);
  EXPECT_NEAR(rad2deg(cameraMountAngles(left.T_BS).y()), 1.0, 1e-9);
  // Right camera 0.5372 m to the right of the left one (camera +x = body -y when level).
  const Eigen::Vector3d b = info.cameras[1].T_BS.translation() - left.T_BS.translation();
  EXPECT_NEAR(b.norm(), 386.1448 / 718.856, 1e-9);
  EXPECT_NEAR(b.y(), -386.1448 / 718.856, 1e-3);
  EXPECT_NEAR(info.median_dt_ns, 103'600'000, 1);
  EXPECT_TRUE(info.has_ground_truth);
  EXPECT_EQ(info.ground_truth_path.filename(), "00.txt");
  const std::vector<Frame> frames = readAll(*seq);
  ASSERT_EQ(frames.size(), 5u);
  EXPECT_EQ(frames[3].left.at<uchar>(0, 0), 3);
  EXPECT_EQ(frames[3].right.at<uchar>(0, 0), 103);
  EXPECT_EQ(frames[4].t_ns, 414'400'000);
}

TEST(Sequence, KittiMountingFromOptionsOrUnknown) {
  const fs::path seq_dir = makeKitti(test::scratchDir("seq_kitti_opts"), 3, 64, 20);
  const std::unique_ptr<Sequence> unknown = openSequence(seq_dir);
  EXPECT_FALSE(unknown->info().cameras[0].has_T_BS);
  EXPECT_FALSE(unknown->info().warnings.empty());
  SequenceOptions opt;
  opt.camera_height_m = 1.7;
  opt.camera_pitch_deg = 2.0;
  const std::unique_ptr<Sequence> given = openSequence(seq_dir, opt);
  EXPECT_TRUE(given->info().cameras[0].has_T_BS);
  EXPECT_DOUBLE_EQ(given->info().cameras[0].T_BS.translation().z(), 1.7);
  EXPECT_NEAR(rad2deg(cameraMountAngles(given->info().cameras[0].T_BS).y()), 2.0, 1e-9);
}

TEST(Sequence, KittiBadFiles) {
  const fs::path seq_dir = makeKitti(test::scratchDir("seq_kitti_bad"), 3, 64, 20);
  writeFile(seq_dir / "times.txt", "0.0\n0.1\n0.1\n");
  expectIoError([&] { openSequence(seq_dir); }, {"times.txt:3", "not increasing"});
  writeFile(seq_dir / "times.txt", "0.0\n0.1\n0.2\n");
  writeFile(seq_dir / "calib.txt", "P0: 1 2 3\n");
  expectIoError([&] { openSequence(seq_dir); }, {"calib.txt:1", "P0", "12 values"});
}

// ---- plain folders ---------------------------------------------------------------------------

TEST(Sequence, FolderWithNanosecondNames) {
  const fs::path dir = test::scratchDir("seq_folder_ns");
  for (int i = 0; i < 4; ++i)
    cv::imwrite((dir / (std::to_string(kT0 + i * kDt) + ".png")).string(), testImage(40, 30, i, 3));
  writeOpenCvYaml(dir / "calib.yml", testCalibration(40, 30));  // not an image: ignored
  SequenceOptions opt;
  opt.calib = dir / "calib.yml";
  const std::unique_ptr<Sequence> seq = openSequence(dir, opt);
  EXPECT_EQ(seq->info().kind, SequenceKind::kFolder);
  EXPECT_EQ(seq->info().frame_count, 4u);
  EXPECT_EQ(seq->info().cameras.size(), 1u);
  EXPECT_EQ(seq->info().first_stamp_ns, kT0);
  const std::vector<Frame> frames = readAll(*seq);
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames[2].t_ns, kT0 + 2 * kDt);
  EXPECT_EQ(frames[2].left.type(), CV_8UC1);  // colour converted
  EXPECT_EQ(frames[2].left.at<uchar>(0, 0), 2);
}

TEST(Sequence, FolderWithFrameNumbersNeedsRate) {
  const fs::path dir = test::scratchDir("seq_folder_rate");
  for (int i : {1, 2, 10})
    cv::imwrite((dir / (std::to_string(i) + ".png")).string(), testImage(20, 10, i));
  expectIoError([&] { openSequence(dir); }, {"seq_folder_rate", "1.png", "frame rate"});
  SequenceOptions opt;
  opt.rate_hz = 10.0;
  const std::unique_ptr<Sequence> seq = openSequence(dir, opt);
  EXPECT_EQ(seq->info().cameras.size(), 0u);
  EXPECT_EQ(seq->info().width, 20);
  EXPECT_NEAR(seq->info().rate_hz, 10.0, 1e-9);
  const std::vector<Frame> frames = readAll(*seq);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[2].left.at<uchar>(0, 0), 10);  // numeric order: 1, 2, 10
  EXPECT_EQ(frames[2].t_ns, 200'000'000);
}

TEST(Sequence, FolderWithSecondsNames) {
  const fs::path dir = test::scratchDir("seq_folder_s");
  for (const char* n : {"12.500", "12.600", "12.700", "13.000"})
    cv::imwrite((dir / (std::string(n) + ".png")).string(), testImage(20, 10, 0));
  const std::unique_ptr<Sequence> seq = openSequence(dir);
  EXPECT_EQ(seq->info().first_stamp_ns, 12'500'000'000);
  EXPECT_EQ(seq->info().last_stamp_ns, 13'000'000'000);
  ASSERT_EQ(seq->info().gaps.size(), 1u);
  EXPECT_EQ(seq->info().gaps[0].index, 3u);
}

TEST(Sequence, RealKittiFramesAsFolder) {
  // The KITTI 00 frames in shared/data are loose files (not a KITTI folder): read as a folder.
  SequenceOptions opt;
  opt.rate_hz = 10.0;
  const std::unique_ptr<Sequence> seq =
      openSequence(test::sharedData() / "kitti/00-frames-0-5", opt);
  EXPECT_EQ(seq->info().kind, SequenceKind::kFolder);
  EXPECT_EQ(seq->info().width, 1241);
  EXPECT_EQ(seq->info().height, 376);
  const std::optional<Frame> f = seq->next();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->left.type(), CV_8UC1);
}

// ---- video -------------------------------------------------------------------------------------

TEST(Sequence, Video) {
  const fs::path dir = test::scratchDir("seq_video");
  const fs::path file = dir / "clip.avi";
  {
    cv::VideoWriter writer(file.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0,
                           cv::Size(64, 48), true);
    if (!writer.isOpened()) GTEST_SKIP() << "cv::VideoWriter cannot write MJPG .avi here";
    for (int i = 0; i < 10; ++i) {
      cv::Mat img(48, 64, CV_8UC3, cv::Scalar(20 * i, 20 * i, 20 * i));
      writer.write(img);
    }
  }
  ASSERT_EQ(detectSequenceKind(file), SequenceKind::kVideo);
  const std::unique_ptr<Sequence> seq = openSequence(file);
  const SequenceInfo& info = seq->info();
  EXPECT_EQ(info.kind, SequenceKind::kVideo);
  EXPECT_EQ(info.frame_count, 10u);
  EXPECT_NEAR(info.rate_hz, 25.0, 1e-6);
  EXPECT_EQ(info.width, 64);
  EXPECT_EQ(info.last_stamp_ns, 360'000'000);
  const std::vector<Frame> frames = readAll(*seq);
  ASSERT_EQ(frames.size(), 10u);
  EXPECT_EQ(frames[5].t_ns, 200'000'000);
  EXPECT_EQ(frames[5].left.type(), CV_8UC1);
  EXPECT_NEAR(frames[5].left.at<uchar>(10, 10), 100, 4);  // MJPG is lossy

  SequenceOptions opt;
  writeSensorYaml(dir / "wrong.yaml", testCalibration(32, 24));
  opt.calib = dir / "wrong.yaml";
  expectIoError([&] { openSequence(file, opt); }, {"wrong.yaml", "32x24"});
  writeFile(dir / "bad.avi", "garbage");
  expectIoError([&] { openSequence(dir / "bad.avi"); }, {"bad.avi"});
}

}  // namespace
}  // namespace agrivo
