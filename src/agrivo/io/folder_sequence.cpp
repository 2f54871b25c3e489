// A plain folder of images (sorted by name, or by number when every name is a number) with
// an optional calibration file. Stamps come from SequenceOptions::rate_hz or from the file
// names (FolderStamps).

#include <algorithm>
#include <cmath>

#include "agrivo/core/error.h"
#include "agrivo/io/sequence_detail.h"

namespace agrivo::detail {
namespace fs = std::filesystem;

namespace {

struct NamedImage {
  fs::path path;
  std::string stem;
};

// Stamps from file names, or nullopt (with *why) when the names are not stamps.
std::optional<std::vector<TimeNs>> stampsFromNames(const std::vector<NamedImage>& images,
                                                   FolderStamps mode, std::string* why) {
  std::vector<TimeNs> t;
  for (const NamedImage& im : images) {
    const bool has_dot = im.stem.find('.') != std::string::npos;
    std::optional<TimeNs> v;
    if (mode == FolderStamps::kSeconds || (mode == FolderStamps::kAuto && has_dot)) {
      v = parseSecondsToNs(im.stem);
    } else {
      v = parseInt64(im.stem);
      // A short integer is a frame number (000001.png), not a time stamp in ns.
      if (v && mode == FolderStamps::kAuto && im.stem.size() < 16) v.reset();
    }
    if (!v) {
      *why = "cannot take a time stamp from the file name '" + im.path.filename().string() +
             "'; give a frame rate (rate_hz, --rate)";
      return std::nullopt;
    }
    t.push_back(*v);
  }
  return t;
}

}  // namespace

std::unique_ptr<Sequence> openFolder(const fs::path& path, const SequenceOptions& o) {
  std::error_code ec;
  SequenceInfo info;
  info.kind = SequenceKind::kFolder;
  info.root = path;

  std::vector<NamedImage> images;
  for (const fs::directory_entry& e : fs::directory_iterator(path, ec))
    if (e.is_regular_file(ec) && isImageFile(e.path()))
      images.push_back({e.path(), e.path().stem().string()});
  if (ec) throw IoError(path.string(), 0, "cannot list folder: " + ec.message());
  if (images.empty()) throw IoError(path.string(), 0, "no image files in folder");

  // Sort numerically when every name is a number (1.png, 2.png, 10.png), else by name.
  const bool all_int = std::all_of(images.begin(), images.end(), [](const NamedImage& im) {
    return parseInt64(im.stem).has_value();
  });
  const bool all_seconds = std::all_of(images.begin(), images.end(), [](const NamedImage& im) {
    return parseSecondsToNs(im.stem).has_value();
  });
  auto key = [&](const NamedImage& im) -> std::int64_t {
    if (all_int) return *parseInt64(im.stem);
    if (all_seconds) return *parseSecondsToNs(im.stem);
    return 0;
  };
  std::sort(images.begin(), images.end(), [&](const NamedImage& a, const NamedImage& b) {
    const std::int64_t ka = key(a), kb = key(b);
    if (ka != kb) return ka < kb;
    return a.path.filename() < b.path.filename();
  });

  std::vector<TimeNs> stamps;
  const bool use_rate = o.folder_stamps == FolderStamps::kRate ||
                        (o.folder_stamps == FolderStamps::kAuto && o.rate_hz > 0.0);
  if (use_rate) {
    for (std::size_t i = 0; i < images.size(); ++i)
      stamps.push_back(static_cast<TimeNs>(std::llround(static_cast<double>(i) * 1e9 / o.rate_hz)));
  } else {
    std::string why;
    std::optional<std::vector<TimeNs>> t = stampsFromNames(images, o.folder_stamps, &why);
    if (!t) throw IoError(path.string(), 0, why);
    stamps = std::move(*t);
    for (std::size_t i = 1; i < stamps.size(); ++i)
      if (stamps[i] <= stamps[i - 1])
        throw IoError(images[i].path.string(), 0,
                      "time stamp from the file name is not later than that of '" +
                          images[i - 1].path.filename().string() + "'");
  }

  std::vector<FileEntry> entries;
  for (std::size_t i = 0; i < images.size(); ++i)
    entries.push_back({stamps[i], images[i].path, {}});
  info.frame_count = entries.size();
  summariseStamps(stamps, &info);

  if (!o.calib.empty()) {
    info.cameras.push_back(readCameraCalibration(o.calib));
    info.width = info.cameras[0].camera.width;
    info.height = info.cameras[0].camera.height;
    for (const std::string& w : info.cameras[0].warnings) info.warnings.push_back(w);
  } else {
    info.warnings.push_back("no calibration file given: images only");
  }
  checkEntries(entries, &info);
  if (info.width <= 0) throw IoError(path.string(), 0, "no readable image in folder");

  auto decoder = makeFileDecoder(std::move(entries), info.width, info.height, o.check_image_size);
  return std::make_unique<Sequence>(std::move(info), std::move(decoder), o.prefetch);
}

}  // namespace agrivo::detail
