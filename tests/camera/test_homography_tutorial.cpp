// OpenCV tutorial "Basic concepts of the homography explained with code", Demo 3
// (shared/data/opencv/tutorial_homography.txt): homography from the camera displacement
// between left02.jpg (image 1) and left01.jpg (image 2) of OpenCV's chessboard images, with
// the intrinsics of left_intrinsics.yml. Checks agrivo's homography functions against the
// published numbers.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "agrivo/camera/ground_plane.h"
#include "test_cameras.h"
#include "test_paths.h"

namespace agrivo {
namespace {

struct BoardPose {
  SE3d T_c_o;                        // board (object) frame in the camera frame
  std::vector<cv::Point2f> corners;  // detected corners (distorted pixels)
};

std::optional<BoardPose> boardPose(const std::string& file, const cv::Mat& K, const cv::Mat& D) {
  const cv::Mat img = cv::imread((test::sharedData() / "opencv/chessboard_stereo" / file).string(),
                                 cv::IMREAD_GRAYSCALE);
  if (img.empty()) return std::nullopt;
  BoardPose out;
  // As in the tutorial: default flags, no cornerSubPix.
  if (!cv::findChessboardCorners(img, cv::Size(9, 6), out.corners)) return std::nullopt;
  std::vector<cv::Point3f> object;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 9; ++j) object.emplace_back(float(j * 0.025), float(i * 0.025), 0.0f);
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(object, out.corners, K, D, rvec, tvec)) return std::nullopt;
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d Re;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Re(r, c) = R.at<double>(r, c);
  out.T_c_o = SE3d(Re, Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
  return out;
}

// |a - b| <= tol * max(1, |b|) element-wise.
template <typename A, typename B>
void expectRelNear(const A& a, const B& b, double tol, const char* what) {
  for (int i = 0; i < b.size(); ++i)
    EXPECT_NEAR(a(i), b(i), tol * std::max(1.0, std::abs(b(i)))) << what << " element " << i;
}

TEST(HomographyTutorial, Demo3HomographyFromCameraDisplacement) {
  const Camera cam = test::opencvLeftCamera();  // the published left_intrinsics.yml values
  const cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  const cv::Mat D(cam.distortion, true);
  const auto pose1 = boardPose("left02.jpg", K, D);
  const auto pose2 = boardPose("left01.jpg", K, D);
  ASSERT_TRUE(pose1.has_value() && pose2.has_value()) << "chessboard not found / images missing";

  // Camera displacement c2 <- c1 (the tutorial's computeC2MC1).
  const SE3d T_c2_c1 = pose2->T_c_o * pose1->T_c_o.inverse();
  Eigen::Vector3d rvec;
  {
    const Eigen::AngleAxisd aa(T_c2_c1.rotation());
    rvec = aa.angle() * aa.axis();
  }
  // Plane of the board in camera 1: n1 = R1 e_z, d1 = n1 . t1 (n1 . p_c1 = d1).
  const Eigen::Vector3d n1 = pose1->T_c_o.rotation().col(2);
  const double d1 = n1.dot(pose1->T_c_o.translation());

  // Published numbers (tutorial_homography.txt, Demo 3 / Demo 4 "from camera displacement").
  // 1e-6 relative: solvePnP of OpenCV 4.6 reproduces the tutorial's (older) build to about
  // 2e-7 relative at worst (rvec/tvec/normal; the homography to ~2e-8), not to rounding, so
  // the tolerance keeps a 5x margin over that.
  const double tol = 1e-6;
  expectRelNear(rvec, Eigen::Vector3d(-0.09198299206413783, -0.5372581036567995, 1.310868863540717),
                tol, "rvec");
  expectRelNear(T_c2_c1.translation(),
                Eigen::Vector3d(0.1578091561210745, 0.005603443652993617, 0.1383378976078466), tol,
                "tvec");
  expectRelNear(n1, Eigen::Vector3d(0.1973513139420654, -0.6283451996579068, 0.752485726743176),
                tol, "normal");
  Eigen::Matrix3d G_published;
  G_published << 0.4160569997384721, -1.306889006892538, 553.7055461075881,  //
      0.7917584252773352, -0.06341244158456338, -108.2770029401219,          //
      0.0005926357240956578, -0.001020651672127799, 1.0;

  const Eigen::Matrix3d H_euclid = euclideanHomography(T_c2_c1, n1, d1);
  const Eigen::Matrix3d G = normalizeHomography(projectiveHomography(H_euclid, cam.K(), cam.K()));
  expectRelNear(G.reshaped(), G_published.reshaped(), tol, "homography");

  // The same through the vehicle-motion form: body = camera (T_BS = identity), the vehicle
  // moved by T_b1_b2 = T_c1_c2, the plane given in body 1.
  const Eigen::Matrix3d G_ground = normalizeHomography(
      groundHomography(cam.K(), SE3d(), T_c2_c1.inverse(), GroundPlane(n1, d1)));
  EXPECT_LT((G_ground - G).norm(), 1e-9 * G.norm());

  // Sanity on the images themselves: the homography maps the undistorted corners of image 1
  // near those of image 2 (real detections: a couple of pixels).
  std::vector<cv::Point2f> u1, u2;
  cv::undistortPoints(pose1->corners, u1, K, D, cv::noArray(), K);
  cv::undistortPoints(pose2->corners, u2, K, D, cv::noArray(), K);
  double max_err = 0.0;
  for (std::size_t i = 0; i < u1.size(); ++i) {
    const auto m = applyHomography(G, Eigen::Vector2d(u1[i].x, u1[i].y));
    ASSERT_TRUE(m.has_value());
    max_err = std::max(max_err, (*m - Eigen::Vector2d(u2[i].x, u2[i].y)).norm());
  }
  EXPECT_LT(max_err, 5.0);
}

}  // namespace
}  // namespace agrivo
