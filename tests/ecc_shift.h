#pragma once
// Sub-pixel image registration for tests: the translation at the peak of the enhanced
// correlation coefficient (cv::findTransformECC), from an initial guess.
#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>

namespace agrivo::test {

/// Translation s with b(p + s) = a(p) (a is the template, b the image searched).
inline cv::Point2d shiftBetween(const cv::Mat& a, const cv::Mat& b, cv::Point2d guess = {0, 0}) {
  cv::Mat warp = (cv::Mat_<float>(2, 3) << 1, 0, static_cast<float>(guess.x), 0, 1,
                  static_cast<float>(guess.y));
  cv::Mat fa, fb;
  a.convertTo(fa, CV_32F);
  b.convertTo(fb, CV_32F);
  cv::findTransformECC(fa, fb, warp, cv::MOTION_TRANSLATION,
                       cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-6),
                       cv::noArray(), 1);
  return {warp.at<float>(0, 2), warp.at<float>(1, 2)};
}

}  // namespace agrivo::test
