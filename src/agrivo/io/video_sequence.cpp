// A video file read with cv::VideoCapture. Frame i is stamped i / fps, fps from the
// container (or SequenceOptions::rate_hz when given). The frame count is the container's;
// a video that ends earlier simply ends.

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "agrivo/core/error.h"
#include "agrivo/io/sequence_detail.h"

namespace agrivo::detail {
namespace fs = std::filesystem;

namespace {

class VideoDecoder final : public FrameDecoder {
 public:
  explicit VideoDecoder(fs::path file) : file_(std::move(file)) {}

  // cv::VideoCapture is not movable: the decoder owns it from the start.
  cv::VideoCapture& capture() { return cap_; }
  void configure(std::size_t count, double rate_hz, int width, int height) {
    count_ = count;
    rate_hz_ = rate_hz;
    width_ = width;
    height_ = height;
  }

  std::size_t size() const override { return count_; }

  std::optional<Frame> decode(std::size_t i) override {
    cv::Mat img;
    try {
      if (!cap_.read(img) || img.empty()) return std::nullopt;
    } catch (const cv::Exception& e) {
      throw IoError(file_.string(), 0, "frame " + std::to_string(i) + ": cannot decode: " + e.msg);
    }
    Frame f;
    f.index = i;
    f.t_ns = static_cast<TimeNs>(std::llround(static_cast<double>(i) * 1e9 / rate_hz_));
    f.left_path = file_;
    if (img.channels() == 3)
      cv::cvtColor(img, f.left, cv::COLOR_BGR2GRAY);
    else if (img.channels() == 4)
      cv::cvtColor(img, f.left, cv::COLOR_BGRA2GRAY);
    else
      f.left = img;
    if (f.left.depth() != CV_8U) f.left.convertTo(f.left, CV_8U);
    if (width_ > 0 && (f.left.cols != width_ || f.left.rows != height_))
      throw IoError(file_.string(), 0,
                    "frame " + std::to_string(i) + " is " + std::to_string(f.left.cols) + "x" +
                        std::to_string(f.left.rows) + ", the calibration says " +
                        std::to_string(width_) + "x" + std::to_string(height_));
    return f;
  }

 private:
  cv::VideoCapture cap_;
  fs::path file_;
  std::size_t count_ = 0;
  double rate_hz_ = 0.0;
  int width_ = 0;
  int height_ = 0;
};

}  // namespace

std::unique_ptr<Sequence> openVideo(const fs::path& path, const SequenceOptions& o) {
  SequenceInfo info;
  info.kind = SequenceKind::kVideo;
  info.root = path;
  auto decoder = std::make_unique<VideoDecoder>(path);
  cv::VideoCapture& cap = decoder->capture();
  try {
    // FFmpeg first (exact fps and frame count from the container), then any backend.
    if (!cap.open(path.string(), cv::CAP_FFMPEG)) cap.open(path.string(), cv::CAP_ANY);
  } catch (const cv::Exception& e) {
    throw IoError(path.string(), 0, "cannot open video: " + e.msg);
  }
  if (!cap.isOpened())
    throw IoError(path.string(), 0, "cannot open video (corrupt, or no decoder for its codec)");
  const double fps = cap.get(cv::CAP_PROP_FPS);
  const double rate = o.rate_hz > 0.0 ? o.rate_hz : fps;
  if (!(rate > 0.0) || !std::isfinite(rate))
    throw IoError(path.string(), 0, "the video gives no frame rate; give one (rate_hz, --rate)");
  const double count = cap.get(cv::CAP_PROP_FRAME_COUNT);
  info.frame_count = count > 0 && std::isfinite(count) ? static_cast<std::size_t>(count) : 0;
  if (info.frame_count == 0) throw IoError(path.string(), 0, "the video has no frames");
  info.width = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH));
  info.height = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_HEIGHT));

  if (!o.calib.empty()) {
    info.cameras.push_back(readCameraCalibration(o.calib));
    checkCalibrationSize(info.cameras[0], info.width, info.height, path);
    for (const std::string& w : info.cameras[0].warnings) info.warnings.push_back(w);
  } else {
    info.warnings.push_back("no calibration file given: images only");
  }
  info.first_stamp_ns = 0;
  info.median_dt_ns = static_cast<TimeNs>(std::llround(1e9 / rate));
  info.last_stamp_ns =
      static_cast<TimeNs>(std::llround(static_cast<double>(info.frame_count - 1) * 1e9 / rate));
  info.rate_hz = rate;

  const int w = o.check_image_size ? info.width : 0;
  decoder->configure(info.frame_count, rate, w, info.height);
  return std::make_unique<Sequence>(std::move(info), std::move(decoder), o.prefetch);
}

}  // namespace agrivo::detail
