// Board specs and detection on OpenCV's real chessboard images.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "agrivo/calib/board.h"
#include "agrivo/core/error.h"
#include "test_paths.h"

namespace agrivo::calib {
namespace {

ImageViewU8 view(const cv::Mat& m) { return ImageViewU8(m.data, m.cols, m.rows, static_cast<std::ptrdiff_t>(m.step)); }

cv::Mat loadGray(const std::string& name) {
  const auto p = test::sharedData() / "opencv" / "chessboard_stereo" / name;
  cv::Mat m = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
  if (m.empty()) ADD_FAILURE() << "cannot read " << p;
  return m;
}

TEST(BoardSpec, ParsesSizeAndRejectsBadInput) {
  EXPECT_EQ(BoardSpec::parseSize("9x6"), std::make_pair(9, 6));
  EXPECT_THROW(BoardSpec::parseSize("9*6"), InvalidArgument);
  EXPECT_THROW(BoardSpec::parseSize("x6"), InvalidArgument);
  EXPECT_THROW(BoardSpec::parseSize("9x6x"), InvalidArgument);
  BoardSpec s;
  std::string why;
  EXPECT_TRUE(s.isValid(&why)) << why;
  s.cols = s.rows = 7;
  EXPECT_FALSE(s.isValid(&why));
  s.cols = 9;
  s.square_m = -1;
  EXPECT_FALSE(s.isValid(&why));
}

TEST(BoardSpec, ObjectPointsFollowOpenCvLayout) {
  BoardSpec s;
  const auto p = s.objectPoints();
  ASSERT_EQ(p.size(), 54u);
  EXPECT_DOUBLE_EQ(p[1].x(), 0.025);
  EXPECT_DOUBLE_EQ(p[9].y(), 0.025);
  s.type = BoardType::kAsymmetricCircles;
  s.cols = 4;
  s.rows = 11;
  const auto a = s.objectPoints();
  EXPECT_DOUBLE_EQ(a[4].x(), 0.025);  // second row shifted by one spacing
}

TEST(DetectBoard, FindsAllCornersOfTheRealLeftImages) {
  BoardSpec s;
  for (const char* n : {"left01.jpg", "left02.jpg", "left14.jpg"}) {
    const cv::Mat g = loadGray(n);
    const BoardDetection d = detectBoard(view(g), s);
    ASSERT_TRUE(d.found) << n << ": " << d.message;
    EXPECT_EQ(d.image_points.size(), 54u);
    EXPECT_TRUE(d.orientation_known) << n;
    EXPECT_GT(d.min_spacing_px, 10.0);
  }
}

TEST(DetectBoard, WrongBoardSizeIsReportedNotThrown) {
  BoardSpec s;
  s.cols = 8;
  s.rows = 5;
  const cv::Mat g = loadGray("left01.jpg");
  const BoardDetection d = detectBoard(view(g), s);
  EXPECT_FALSE(d.found);
  EXPECT_NE(d.message.find("8x5"), std::string::npos) << d.message;
}

TEST(DetectBoard, BlankImageHasNoBoard) {
  cv::Mat g(480, 640, CV_8UC1, cv::Scalar(128));
  const BoardDetection d = detectBoard(view(g), BoardSpec{});
  EXPECT_FALSE(d.found);
  EXPECT_FALSE(d.message.empty());
}

TEST(DetectBoard, CanonicalOrderIsTheSameAfterRotatingTheImage) {
  // Rotating the image by 180 degrees may make OpenCV start at the other end of the board;
  // the colour rule must still put point 0 at the same physical corner.
  const cv::Mat g = loadGray("left01.jpg");
  cv::Mat r;
  cv::rotate(g, r, cv::ROTATE_180);
  const BoardDetection a = detectBoard(view(g), BoardSpec{});
  const BoardDetection b = detectBoard(view(r), BoardSpec{});
  ASSERT_TRUE(a.found && b.found);
  for (std::size_t k : {std::size_t{0}, std::size_t{8}, std::size_t{53}}) {
    const Eigen::Vector2d back(g.cols - 1 - b.image_points[k].x(), g.rows - 1 - b.image_points[k].y());
    EXPECT_LT((back - a.image_points[k]).norm(), 0.3) << "point " << k;
  }
}

TEST(DetectBoard, CircleGridsFollowTheirObjectPoints) {
  for (BoardType type : {BoardType::kCircles, BoardType::kAsymmetricCircles}) {
    BoardSpec s;
    s.type = type;
    s.cols = 4;
    s.rows = type == BoardType::kCircles ? 5 : 11;
    s.square_m = 0.02;
    // Draw the grid: 1 m = 1500 px, dark circles on white.
    cv::Mat img(640, 640, CV_8UC1, cv::Scalar(235));
    const auto pts = s.objectPoints();
    for (const auto& p : pts)
      cv::circle(img, cv::Point(static_cast<int>(std::lround(100 + 1500 * p.x())), static_cast<int>(std::lround(90 + 1500 * p.y()))),
                 9, cv::Scalar(20), cv::FILLED, cv::LINE_AA);
    const BoardDetection d = detectBoard(view(img), s);
    ASSERT_TRUE(d.found) << toString(type) << ": " << d.message;
    ASSERT_EQ(d.image_points.size(), pts.size());
    // Same similarity for every point (up to OpenCV's choice of start corner, which a
    // 180-degree turn of the whole grid would show as a negative scale).
    const Eigen::Vector2d o = d.image_points[0];
    const Eigen::Vector2d ex = (d.image_points[1] - o) / (pts[1].x() - pts[0].x());
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const Eigen::Vector2d ey(-ex.y(), ex.x());
      const Eigen::Vector2d pred = o + ex * (pts[k].x() - pts[0].x()) + ey * (pts[k].y() - pts[0].y());
      EXPECT_LT((pred - d.image_points[k]).norm(), 0.5) << toString(type) << " point " << k;
    }
  }
}

}  // namespace
}  // namespace agrivo::calib

#ifdef AGRIVO_TEST_HAVE_ARUCO
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>

namespace agrivo::calib {
namespace {

TEST(DetectBoard, CharucoCornersCarryTheirBoardCoordinates) {
  ASSERT_TRUE(charucoAvailable());
  BoardSpec s;
  s.type = BoardType::kCharuco;
  s.cols = 7;
  s.rows = 5;
  s.square_m = 0.04;
  s.marker_m = 0.03;
  const auto board = cv::aruco::CharucoBoard::create(7, 5, 0.04f, 0.03f, cv::aruco::getPredefinedDictionary(0));
  cv::Mat img;
  board->draw(cv::Size(760, 560), img, 20, 1);
  const BoardDetection d = detectBoard(view(img), s);
  ASSERT_TRUE(d.found) << d.message;
  EXPECT_EQ(d.image_points.size(), 24u);  // (7 - 1) x (5 - 1) inner corners
  // Board coordinates and image positions must be related by one homography (a frontal
  // drawing: a similarity), which a wrong id-to-coordinate map would break.
  std::vector<cv::Point2f> obj, imgp;
  for (std::size_t k = 0; k < d.image_points.size(); ++k) {
    obj.emplace_back(static_cast<float>(d.object_points[k].x()), static_cast<float>(d.object_points[k].y()));
    imgp.emplace_back(static_cast<float>(d.image_points[k].x()), static_cast<float>(d.image_points[k].y()));
  }
  const cv::Mat H = cv::findHomography(obj, imgp, 0);
  std::vector<cv::Point2f> back;
  cv::perspectiveTransform(obj, back, H);
  for (std::size_t k = 0; k < back.size(); ++k) EXPECT_LT(cv::norm(back[k] - imgp[k]), 0.5) << "corner " << k;
}

}  // namespace
}  // namespace agrivo::calib
#endif
