// StereoDownOptions: presets, validation, YAML reading (errors name file and key) and the
// round trip.
#include <gtest/gtest.h>

#include <fstream>

#include "agrivo/core/error.h"
#include "agrivo/io/stereo_down_config.h"
#include "test_paths.h"

namespace agrivo {
namespace {

TEST(StereoDownOptions, PresetsAreValidAndDiffer) {
  std::string why;
  EXPECT_TRUE(StereoDownOptions::seedPreset().isValid(&why)) << why;
  EXPECT_TRUE(StereoDownOptions::defaultPreset().isValid(&why)) << why;
  const StereoDownOptions s = StereoDownOptions::seedPreset();
  EXPECT_EQ(s.window_size, 51);
  EXPECT_EQ(s.windows_x * s.windows_y, 1);
  EXPECT_FALSE(s.estimate_heading);
  EXPECT_FALSE(s.keyframes);
  EXPECT_FALSE(s.direct_refinement);  // the paper's windows only
  EXPECT_TRUE(StereoDownOptions::defaultPreset().direct_refinement);
  EXPECT_EQ(stereoDownOptionsToYaml(StereoDownOptions::defaultPreset()),
            stereoDownOptionsToYaml(StereoDownOptions{}));
}

TEST(StereoDownOptions, InvalidValuesAreNamed) {
  std::string why;
  StereoDownOptions o;
  o.window_size = 30;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_NE(why.find("window_size"), std::string::npos);
  o = {};
  o.max_height_m = o.min_height_m;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_NE(why.find("max_height_m"), std::string::npos);
  o = {};
  o.min_windows = 1;  // heading estimated: needs two
  EXPECT_FALSE(o.isValid(&why));
  o = {};
  o.direct_stereo_window = 8;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_NE(why.find("direct_stereo_window"), std::string::npos);
  o = {};
  o.direct_keyframe_rms_ratio = 1.0;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_NE(why.find("direct_keyframe_rms_ratio"), std::string::npos);
  o = {};
  o.direct_highpass_sigma = -1.0;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_NE(why.find("direct_highpass_sigma"), std::string::npos);
  o = {};
  o.direct_cell_px = 1;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_NE(why.find("direct_cell_px"), std::string::npos);
}

TEST(StereoDownConfig, YamlRoundTripAndOverrides) {
  StereoDownOptions o = StereoDownOptions::seedPreset();
  o.gate_range = 0.123456789;
  o.window_size = 45;
  const StereoDownOptions back = parseStereoDownOptions(stereoDownOptionsToYaml(o), StereoDownOptions{});
  EXPECT_EQ(stereoDownOptionsToYaml(back), stereoDownOptionsToYaml(o));
  EXPECT_DOUBLE_EQ(back.gate_range, 0.123456789);
  // The coarse search (off by default) is read and written like every other field.
  EXPECT_EQ(StereoDownOptions{}.coarse_search_scale, 1);
  const StereoDownOptions c =
      parseStereoDownOptions("coarse_search_scale: 8\ncoarse_window_size: 21\n", StereoDownOptions{});
  EXPECT_EQ(c.coarse_search_scale, 8);
  EXPECT_EQ(c.coarse_window_size, 21);
  const StereoDownOptions dr =
      parseStereoDownOptions("direct_refinement: false\ndirect_min_gradient: 6.5\n", StereoDownOptions{});
  EXPECT_FALSE(dr.direct_refinement);
  EXPECT_DOUBLE_EQ(dr.direct_min_gradient, 6.5);
  EXPECT_EQ(stereoDownOptionsToYaml(parseStereoDownOptions(stereoDownOptionsToYaml(c), StereoDownOptions{})),
            stereoDownOptionsToYaml(c));

  const auto dir = test::scratchDir("stereo_down_config");
  const auto file = dir / "opts.yaml";
  std::ofstream(file) << "preset: seed\nwindow_size: 41\nkeyframes: true\n";
  const StereoDownOptions r = readStereoDownOptions(file, StereoDownOptions{});
  EXPECT_EQ(r.window_size, 41);
  EXPECT_TRUE(r.keyframes);
  EXPECT_FALSE(r.estimate_heading);  // from the seed preset
}

TEST(StereoDownConfig, ErrorsNameFileAndKey) {
  const auto dir = test::scratchDir("stereo_down_config");
  auto expectError = [&](const std::string& text, const std::string& needle) {
    const auto file = dir / "bad.yaml";
    std::ofstream(file) << text;
    try {
      readStereoDownOptions(file, StereoDownOptions{});
      ADD_FAILURE() << "no error for: " << text;
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expectError("window_sise: 31\n", "window_sise");
  expectError("window_size: many\n", "window_size");
  expectError("window_size: 32\n", "window_size");
  expectError("keyframes: [1, 2]\n", "keyframes");
  expectError("preset: best\n", "preset");
  expectError("coarse_search_scale: 0\n", "coarse_search_scale");
  expectError("coarse_window_size: 16\n", "coarse_window_size");
  expectError("window_size: [\n", "malformed");
  EXPECT_THROW(readStereoDownOptions(dir / "missing.yaml", StereoDownOptions{}), IoError);
}

}  // namespace
}  // namespace agrivo
