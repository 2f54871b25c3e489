// Stereo calibration on OpenCV's 13 real chessboard pairs. OpenCV's own stereoCalibrate
// (FIX_INTRINSIC, independent rerun in REFERENCE_rerun_opencv4.6.txt) gives a baseline of
// 0.0836 (board units, square 0.025) with T = (-0.0836, 0.0010, 0.0013).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "agrivo/calib/stereo.h"
#include "test_paths.h"

namespace agrivo::calib {
namespace {

std::vector<StereoPair> realPairs() {
  std::vector<StereoPair> pairs;
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    StereoPair p;
    for (const char* side : {"left", "right"}) {
      const std::string name = side + std::string(i < 10 ? "0" : "") + std::to_string(i) + ".jpg";
      const cv::Mat g = cv::imread((test::sharedData() / "opencv" / "chessboard_stereo" / name).string(),
                                   cv::IMREAD_GRAYSCALE);
      if (g.empty()) {
        ADD_FAILURE() << "cannot read " << name;
        continue;
      }
      const BoardDetection d =
          detectBoard(ImageViewU8(g.data, g.cols, g.rows, static_cast<std::ptrdiff_t>(g.step)), BoardSpec{});
      (std::string(side) == "left" ? p.left : p.right) = d.found ? makeView(name, d) : CalibrationView{name, {}, {}};
    }
    pairs.push_back(p);
  }
  return pairs;
}

TEST(Stereo, RealPairsGiveAConsistentBaselineAndRowAlignedRectification) {
  const auto pairs = realPairs();
  StereoOptions o;
  o.intrinsics.fix_aspect_ratio = true;
  const StereoResult r = calibrateStereo(pairs, 640, 480, o);
  ASSERT_TRUE(r.ok) << (r.problems.empty() ? "" : r.problems[0]);
  EXPECT_EQ(r.pairs_used, 13);
  // Right camera to the right of the left one (+x), ~3.3 squares away.
  EXPECT_GT(r.T_S0_S1.translation().x(), 0.0);
  EXPECT_NEAR(r.baseline_m, 0.0836, 0.002);
  EXPECT_LT(r.T_S0_S1.rotationAngle(), 0.02);
  // Consistency over subsets: leave-one-pair-out baselines within 1 % of each other.
  ASSERT_EQ(r.subset_baselines_m.size(), 13u);
  EXPECT_LT(r.baseline_spread_m, 0.01 * r.baseline_m);
  EXPECT_GT(r.baseline_spread_m, 0.0);
  // Rectified corners on the same rows to within 0.5 px (RMS over all corners, and per pair
  // for all but pair 05, whose first board column zigzags by ~1 px in right05.jpg: a
  // detector artefact of OpenCV's corners on that image, max row error ~3.5 px there).
  EXPECT_LT(r.row_error_rms_px, 0.5);
  ASSERT_EQ(r.pair_row_error_rms_px.size(), 13u);
  int pairs_within = 0;
  for (double e : r.pair_row_error_rms_px) pairs_within += e < 0.5;
  EXPECT_GE(pairs_within, 12);
  EXPECT_LT(r.epipolar_rms_px, 0.5);
  std::printf("baseline %.5f spread %.5f (%.2f %%) jackknife std %.5f rms %.3f epipolar rms %.3f max %.3f "
              "rows rms %.3f max %.3f\n",
              r.baseline_m, r.baseline_spread_m, 100 * r.baseline_spread_m / r.baseline_m, r.baseline_std_m,
              r.rms_px, r.epipolar_rms_px, r.epipolar_max_px, r.row_error_rms_px, r.row_error_max_px);
}

TEST(Stereo, FisheyeModelGivesTheSameBaseline) {
  StereoOptions o;
  o.intrinsics.model = DistortionModel::kEquidistant;
  o.subset_spread = false;
  const StereoResult r = calibrateStereo(realPairs(), 640, 480, o);
  ASSERT_TRUE(r.ok) << (r.problems.empty() ? "" : r.problems[0]);
  EXPECT_EQ(r.cam0.model, DistortionModel::kEquidistant);
  EXPECT_NEAR(r.baseline_m, 0.0836, 0.002);
  EXPECT_LT(r.row_error_rms_px, 0.5);
}

TEST(Stereo, TooFewPairsIsReported) {
  auto pairs = realPairs();
  pairs.resize(3);
  for (auto& p : pairs) p.right = CalibrationView{p.right.label, {}, {}};
  const StereoResult r = calibrateStereo(pairs, 640, 480);
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.problems.empty());
}

}  // namespace
}  // namespace agrivo::calib
