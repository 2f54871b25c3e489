// Intrinsics on OpenCV's 13 real left images against OpenCV's stored result
// (left_intrinsics.yml: fx = fy = 535.9157, cx = 342.2832, cy = 235.5708, RMS 0.3926 px,
// CALIB_FIX_ASPECT_RATIO).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "agrivo/calib/intrinsics.h"
#include "test_paths.h"

namespace agrivo::calib {
namespace {

std::vector<CalibrationView> realViews(const std::string& side) {
  std::vector<CalibrationView> views;
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    const std::string name = side + (i < 10 ? "0" : "") + std::to_string(i) + ".jpg";
    const cv::Mat g = cv::imread((test::sharedData() / "opencv" / "chessboard_stereo" / name).string(),
                                 cv::IMREAD_GRAYSCALE);
    if (g.empty()) {
      ADD_FAILURE() << "cannot read " << name;
      continue;
    }
    const BoardDetection d = detectBoard(ImageViewU8(g.data, g.cols, g.rows, static_cast<std::ptrdiff_t>(g.step)), BoardSpec{});
    if (d.found) views.push_back(makeView(name, d));
  }
  return views;
}

TEST(Intrinsics, RealLeftImagesMatchOpenCvsStoredResult) {
  const auto views = realViews("left");
  ASSERT_EQ(views.size(), 13u);
  IntrinsicsOptions o;
  o.fix_aspect_ratio = true;
  const IntrinsicsResult r = calibrateIntrinsics(views, 640, 480, o);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.views_used, 13);
  const Camera& c = r.camera;
  EXPECT_NEAR(c.fx, 535.9157, 0.005 * 535.9157);
  EXPECT_NEAR(c.fy, 535.9157, 0.005 * 535.9157);
  EXPECT_DOUBLE_EQ(c.fx, c.fy);
  EXPECT_NEAR(c.cx, 342.2832, 0.005 * 342.2832);
  EXPECT_NEAR(c.cy, 235.5708, 0.005 * 235.5708);
  EXPECT_NEAR(r.rms_px, 0.3926, 0.02);
  ASSERT_EQ(c.distortion.size(), 5u);
  EXPECT_NEAR(c.distortion[0], -0.2664, 0.02);
  // left02 is OpenCV's worst view (1.18 px) too.
  EXPECT_EQ(r.views[1].label, "left02.jpg");
  const auto worst = std::max_element(r.views.begin(), r.views.end(),
                                      [](const ViewReport& a, const ViewReport& b) { return a.rms_px < b.rms_px; });
  EXPECT_EQ(worst->label, "left02.jpg");
  EXPECT_TRUE(r.trustworthy) << (r.problems.empty() ? "" : r.problems[0]);
  RecordProperty("fx", std::to_string(c.fx));
  std::printf("fx %.4f fy %.4f cx %.4f cy %.4f rms %.4f coverage %.2f\n", c.fx, c.fy, c.cx, c.cy, r.rms_px,
              r.coverage.fraction);
}

TEST(Intrinsics, FisheyeModelAlsoFitsTheRealImages) {
  const auto views = realViews("left");
  IntrinsicsOptions o;
  o.model = DistortionModel::kEquidistant;
  const IntrinsicsResult r = calibrateIntrinsics(views, 640, 480, o);
  ASSERT_TRUE(r.ok) << (r.problems.empty() ? "" : r.problems[0]);
  EXPECT_EQ(r.camera.model, DistortionModel::kEquidistant);
  EXPECT_LT(r.rms_px, 1.0);
  EXPECT_NEAR(r.camera.cx, 342.3, 10.0);
  std::printf("fisheye fx %.3f fy %.3f cx %.3f cy %.3f rms %.4f\n", r.camera.fx, r.camera.fy, r.camera.cx,
              r.camera.cy, r.rms_px);
}

TEST(Intrinsics, TooFewViewsIsNotOk) {
  auto views = realViews("left");
  views.resize(2);
  const IntrinsicsResult r = calibrateIntrinsics(views, 640, 480);
  EXPECT_FALSE(r.ok);
  ASSERT_FALSE(r.problems.empty());
  EXPECT_NE(r.problems[0].find("only 2"), std::string::npos);
}

TEST(Intrinsics, FewViewsWithPoorCoverageAreNotTrustworthy) {
  auto views = realViews("left");
  views.resize(4);
  const IntrinsicsResult r = calibrateIntrinsics(views, 640, 480);
  ASSERT_TRUE(r.ok);
  EXPECT_FALSE(r.trustworthy);
}

TEST(Intrinsics, AViewWithAWrongCornerIsRejected) {
  auto views = realViews("left");
  ASSERT_EQ(views.size(), 13u);  // (without the real images, a failure rather than a crash)
  // Swap two corners of one view: a detection error of several pixels.
  std::swap(views[4].image_points[10], views[4].image_points[30]);
  const IntrinsicsResult r = calibrateIntrinsics(views, 640, 480);
  ASSERT_TRUE(r.ok);
  EXPECT_FALSE(r.views[4].used);
  EXPECT_FALSE(r.views[4].rejected_because.empty());
  EXPECT_EQ(r.views_used, 12);
}

}  // namespace
}  // namespace agrivo::calib
