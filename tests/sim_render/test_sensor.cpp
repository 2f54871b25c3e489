#include <gtest/gtest.h>

#include <cmath>

#include "agrivo/core/error.h"
#include "agrivo/sim/sensor.h"

namespace agrivo::sim {

TEST(Sensor, GammaAndExposureWithoutNoise) {
  cv::Mat rad(10, 10, CV_32FC1, cv::Scalar(0.25));
  SensorOptions o;
  o.noise = false;
  o.vignetting = 0.0;
  const cv::Mat img = applySensor(rad, o, 1.0, 1);
  EXPECT_EQ(img.type(), CV_8UC1);
  EXPECT_NEAR(img.at<std::uint8_t>(5, 5), std::round(255 * std::pow(0.25, 1 / 2.2)), 1.0);
  const cv::Mat bright = applySensor(rad, o, 8.0, 1);  // saturates
  EXPECT_EQ(bright.at<std::uint8_t>(3, 3), 255);
}

TEST(Sensor, VignettingDarkensCorners) {
  cv::Mat rad(100, 100, CV_32FC1, cv::Scalar(0.5));
  SensorOptions o;
  o.noise = false;
  o.vignetting = 0.3;
  const cv::Mat img = applySensor(rad, o, 1.0, 1);
  EXPECT_LT(img.at<std::uint8_t>(0, 0) + 5, img.at<std::uint8_t>(50, 50));
}

TEST(Sensor, NoiseIsDeterministicAndHasTheModelledSpread) {
  cv::Mat rad(200, 200, CV_32FC1, cv::Scalar(0.3));
  SensorOptions o;
  o.vignetting = 0.0;
  o.gamma = 1.0;
  const cv::Mat a = applySensor(rad, o, 1.0, 42), b = applySensor(rad, o, 1.0, 42), c = applySensor(rad, o, 1.0, 43);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0.0);
  cv::Scalar mean, sd;
  cv::meanStdDev(a, mean, sd);
  const double e = 0.3 * o.full_well_e;
  const double expected_sd = 255.0 * std::sqrt(e + o.read_noise_e * o.read_noise_e) / o.full_well_e;
  EXPECT_NEAR(mean[0], 255 * 0.3, 0.5);
  EXPECT_NEAR(sd[0], std::sqrt(expected_sd * expected_sd + 1.0 / 12.0), 0.1);  // + quantisation
}

TEST(Sensor, BadOptionsThrow) {
  cv::Mat rad(4, 4, CV_32FC1, cv::Scalar(0.3));
  SensorOptions o;
  o.gamma = 0.0;
  EXPECT_THROW(applySensor(rad, o, 1.0, 1), InvalidArgument);
}

}  // namespace agrivo::sim
