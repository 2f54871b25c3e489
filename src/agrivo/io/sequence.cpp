#include "agrivo/io/sequence.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "agrivo/core/error.h"
#include "agrivo/io/sequence_detail.h"

namespace agrivo {
namespace fs = std::filesystem;

std::string toString(SequenceKind kind) {
  switch (kind) {
    case SequenceKind::kAsl:
      return "asl";
    case SequenceKind::kKitti:
      return "kitti";
    case SequenceKind::kFolder:
      return "folder";
    case SequenceKind::kVideo:
      return "video";
  }
  return "unknown";
}

bool SequenceOptions::isValid(std::string* why) const {
  std::string msg;
  if (prefetch < 1)
    msg = "prefetch must be at least 1";
  else if (!(rate_hz >= 0.0) || !std::isfinite(rate_hz))
    msg = "rate_hz must be finite and >= 0";
  else if (folder_stamps == FolderStamps::kRate && !(rate_hz > 0.0))
    msg = "folder_stamps = kRate needs rate_hz > 0";
  else if (max_stereo_offset_ns < 0)
    msg = "max_stereo_offset_ns must be >= 0";
  else if (camera_height_m && !(*camera_height_m > 0.0 && std::isfinite(*camera_height_m)))
    msg = "camera_height_m must be positive";
  else if ((camera_pitch_deg && !std::isfinite(*camera_pitch_deg)) ||
           (camera_roll_deg && !std::isfinite(*camera_roll_deg)))
    msg = "camera_pitch_deg and camera_roll_deg must be finite";
  if (msg.empty()) return true;
  if (why) *why = msg;
  return false;
}

double SequenceInfo::durationSeconds() const { return nsToSeconds(last_stamp_ns - first_stamp_ns); }

void summariseStamps(const std::vector<TimeNs>& stamps, SequenceInfo* info) {
  info->gaps.clear();
  info->median_dt_ns = 0;
  info->rate_hz = 0.0;
  info->first_stamp_ns = stamps.empty() ? 0 : stamps.front();
  info->last_stamp_ns = stamps.empty() ? 0 : stamps.back();
  if (stamps.size() < 2) return;
  std::vector<TimeNs> dts;
  dts.reserve(stamps.size() - 1);
  for (std::size_t i = 1; i < stamps.size(); ++i) dts.push_back(stamps[i] - stamps[i - 1]);
  std::vector<TimeNs> sorted = dts;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2),
                   sorted.end());
  info->median_dt_ns = sorted[sorted.size() / 2];
  if (info->median_dt_ns > 0) info->rate_hz = 1e9 / static_cast<double>(info->median_dt_ns);
  for (std::size_t i = 0; i < dts.size(); ++i)
    if (static_cast<double>(dts[i]) > 1.5 * static_cast<double>(info->median_dt_ns))
      info->gaps.push_back({i + 1, dts[i]});
}

// ---------------------------------------------------------------------------------------------
// The decoding thread and its bounded queue.

struct Sequence::State {
  // One decoded frame or the error of one frame.
  struct Item {
    std::optional<Frame> frame;
    std::exception_ptr error;
  };
  std::mutex mutex;
  std::condition_variable has_item;   // signalled when an item is pushed or decoding ends
  std::condition_variable has_space;  // signalled when an item is taken or stop is asked
  std::deque<Item> items;
  bool stop = false;      // the consumer is going away
  bool finished = false;  // the decoder has produced its last item
  bool started = false;
  std::thread thread;
};

Sequence::Sequence(SequenceInfo info, std::unique_ptr<detail::FrameDecoder> decoder,
                   std::size_t prefetch)
    : info_(std::move(info)),
      decoder_(std::move(decoder)),
      prefetch_(std::max<std::size_t>(1, prefetch)),
      state_(std::make_unique<State>()) {}

Sequence::~Sequence() {
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->stop = true;
  }
  state_->has_space.notify_all();
  if (state_->thread.joinable()) state_->thread.join();
}

void Sequence::run() {
  State& s = *state_;
  const std::size_t n = decoder_->size();
  for (std::size_t i = 0; i < n; ++i) {
    {
      std::unique_lock<std::mutex> lock(s.mutex);
      s.has_space.wait(lock, [&] { return s.stop || s.items.size() < prefetch_; });
      if (s.stop) break;
    }
    State::Item item;
    bool end = false;
    try {
      item.frame = decoder_->decode(i);
      end = !item.frame;
    } catch (const IoError&) {
      item.error = std::current_exception();
    } catch (const std::exception& e) {
      item.error = std::make_exception_ptr(
          IoError(info_.root.string(), 0, "frame " + std::to_string(i) + ": " + e.what()));
    } catch (...) {
      item.error = std::make_exception_ptr(
          IoError(info_.root.string(), 0, "frame " + std::to_string(i) + ": unknown error"));
    }
    if (end) break;
    {
      std::lock_guard<std::mutex> lock(s.mutex);
      s.items.push_back(std::move(item));
    }
    s.has_item.notify_one();
  }
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    s.finished = true;
  }
  s.has_item.notify_all();
}

std::optional<Frame> Sequence::next() {
  State& s = *state_;
  if (!s.started) {
    s.started = true;
    s.thread = std::thread([this] { run(); });
  }
  State::Item item;
  {
    std::unique_lock<std::mutex> lock(s.mutex);
    s.has_item.wait(lock, [&] { return !s.items.empty() || s.finished; });
    if (s.items.empty()) return std::nullopt;
    item = std::move(s.items.front());
    s.items.pop_front();
  }
  s.has_space.notify_one();
  if (item.error) std::rethrow_exception(item.error);
  return std::move(item.frame);
}

// ---------------------------------------------------------------------------------------------
// Helpers

namespace detail {

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::optional<std::int64_t> parseInt64(std::string_view s) {
  s = trim(s);
  if (s.empty()) return std::nullopt;
  std::int64_t v = 0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (res.ec != std::errc() || res.ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

namespace {
std::string lowerExtension(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}
}  // namespace

bool isImageFile(const fs::path& p) {
  static const char* const kExt[] = {".png",  ".jpg", ".jpeg", ".bmp", ".tif",
                                     ".tiff", ".pgm", ".ppm",  ".pnm", ".webp"};
  const std::string e = lowerExtension(p);
  return std::any_of(std::begin(kExt), std::end(kExt), [&](const char* x) { return e == x; });
}

bool isVideoFile(const fs::path& p) {
  static const char* const kExt[] = {".avi", ".mp4",  ".mkv", ".mov",  ".mpg",  ".mpeg",
                                     ".m4v", ".webm", ".wmv", ".h264", ".mjpg", ".mjpeg"};
  const std::string e = lowerExtension(p);
  return std::any_of(std::begin(kExt), std::end(kExt), [&](const char* x) { return e == x; });
}

fs::path firstExisting(const std::vector<fs::path>& candidates) {
  std::error_code ec;
  for (const fs::path& p : candidates)
    if (fs::is_regular_file(p, ec)) return p;
  return {};
}

cv::Mat readGrayImage(const fs::path& file, int width, int height) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw IoError(file.string(), 0, "image file not found");
  cv::Mat img;
  try {
    img = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw IoError(file.string(), 0, "cannot decode image: " + e.msg);
  }
  if (img.empty())
    throw IoError(file.string(), 0, "cannot decode image (corrupt or unknown format)");
  if (img.depth() == CV_16U) {
    img.convertTo(img, CV_8U, 1.0 / 256.0);
  } else if (img.depth() != CV_8U) {
    cv::Mat tmp;
    cv::normalize(img, tmp, 0, 255, cv::NORM_MINMAX, CV_8U);
    img = tmp;
  }
  if (img.channels() == 3) {
    cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
  } else if (img.channels() == 4) {
    cv::cvtColor(img, img, cv::COLOR_BGRA2GRAY);
  } else if (img.channels() != 1) {
    throw IoError(file.string(), 0,
                  "unsupported image with " + std::to_string(img.channels()) + " channels");
  }
  if (width > 0 && (img.cols != width || img.rows != height))
    throw IoError(file.string(), 0,
                  "image is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                      ", the calibration says " + std::to_string(width) + "x" +
                      std::to_string(height));
  return img;
}

std::optional<cv::Size> probeImageSize(const fs::path& file) {
  try {
    const cv::Mat img = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
    if (img.empty()) return std::nullopt;
    return img.size();
  } catch (const cv::Exception&) {
    return std::nullopt;
  }
}

void checkCalibrationSize(const CameraCalibration& calib, int width, int height,
                          const fs::path& image) {
  if (calib.camera.width != width || calib.camera.height != height)
    throw IoError(calib.source.string(), 0,
                  "calibration resolution " + std::to_string(calib.camera.width) + "x" +
                      std::to_string(calib.camera.height) + " differs from the images (" +
                      image.string() + " is " + std::to_string(width) + "x" +
                      std::to_string(height) + ")");
}

void checkEntries(const std::vector<FileEntry>& entries, SequenceInfo* info) {
  std::error_code ec;
  bool probed = false;
  for (const FileEntry& e : entries) {
    for (const fs::path* p : {&e.left, &e.right}) {
      if (p->empty()) continue;
      if (!fs::is_regular_file(*p, ec)) {
        info->missing_images.push_back(*p);
        continue;
      }
      if (probed) continue;
      const std::optional<cv::Size> size = probeImageSize(*p);
      if (!size) continue;  // corrupt: next() reports it for this frame
      probed = true;
      if (info->width <= 0) {
        info->width = size->width;
        info->height = size->height;
      } else if (size->width != info->width || size->height != info->height) {
        if (!info->cameras.empty())
          checkCalibrationSize(info->cameras.front(), size->width, size->height, *p);
        throw IoError(p->string(), 0, "image size differs from the sequence's");
      }
    }
  }
  if (!info->missing_images.empty())
    info->warnings.push_back(std::to_string(info->missing_images.size()) +
                             " image file(s) listed but missing, the first " +
                             info->missing_images.front().string());
}

namespace {
class FileDecoder final : public FrameDecoder {
 public:
  FileDecoder(std::vector<FileEntry> entries, int width, int height, bool check_size)
      : entries_(std::move(entries)), width_(check_size ? width : 0), height_(height) {}
  std::size_t size() const override { return entries_.size(); }
  std::optional<Frame> decode(std::size_t i) override {
    const FileEntry& e = entries_[i];
    Frame f;
    f.index = i;
    f.t_ns = e.t_ns;
    f.left_path = e.left;
    f.right_path = e.right;
    f.left = readGrayImage(e.left, width_, height_);
    if (!e.right.empty()) f.right = readGrayImage(e.right, width_, height_);
    return f;
  }

 private:
  std::vector<FileEntry> entries_;
  int width_ = 0;
  int height_ = 0;
};
}  // namespace

std::unique_ptr<FrameDecoder> makeFileDecoder(std::vector<FileEntry> entries, int width, int height,
                                              bool check_size) {
  return std::make_unique<FileDecoder>(std::move(entries), width, height, check_size);
}

fs::path aslBase(const fs::path& path) {
  std::error_code ec;
  for (const fs::path& base : {path, path / "mav0"})
    if (fs::is_regular_file(base / "cam0" / "data.csv", ec)) return base;
  return {};
}

bool isKittiFolder(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path / "times.txt", ec) && fs::is_directory(path / "image_0", ec);
}

}  // namespace detail

std::optional<SequenceKind> detectSequenceKind(const fs::path& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec))
    return detail::isVideoFile(path) ? std::optional(SequenceKind::kVideo) : std::nullopt;
  if (!fs::is_directory(path, ec)) return std::nullopt;
  if (!detail::aslBase(path).empty()) return SequenceKind::kAsl;
  if (detail::isKittiFolder(path)) return SequenceKind::kKitti;
  for (const fs::directory_entry& e : fs::directory_iterator(path, ec))
    if (e.is_regular_file(ec) && detail::isImageFile(e.path())) return SequenceKind::kFolder;
  return std::nullopt;
}

std::unique_ptr<Sequence> openSequence(const fs::path& path_in, const SequenceOptions& options) {
  fs::path path = path_in;
  if (!path.has_filename() && path.has_parent_path()) path = path.parent_path();  // "dir/"
  std::string why;
  if (!options.isValid(&why)) throw InvalidArgument("SequenceOptions: " + why);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(path.string(), 0, "no such file or folder");
  const std::optional<SequenceKind> kind = detectSequenceKind(path);
  if (!kind) {
    if (fs::is_regular_file(path, ec))
      throw IoError(path.string(), 0, "not a video file (by its extension) nor a sequence folder");
    throw IoError(path.string(), 0,
                  "unknown sequence layout: expected an ASL/EuRoC folder (cam0/data.csv), a KITTI "
                  "folder (image_0/, times.txt, calib.txt), a folder of images or a video file");
  }
  switch (*kind) {
    case SequenceKind::kAsl:
      return detail::openAsl(path, options);
    case SequenceKind::kKitti:
      return detail::openKitti(path, options);
    case SequenceKind::kFolder:
      return detail::openFolder(path, options);
    case SequenceKind::kVideo:
      return detail::openVideo(path, options);
  }
  throw IoError(path.string(), 0, "unknown sequence layout");
}

}  // namespace agrivo
