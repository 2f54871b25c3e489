#pragma once
// The ground materials of the simulator and their factory.
//
// Every material is a pure function of (x, y, seed) over the unbounded plane: no global map,
// tiles in any order and on any thread. Values are texel-box averages (band-limited):
//  - noise (material_noise.h): exact box average of hash-based value-noise octaves; octaves
//    finer than a quarter texel are dropped;
//  - objects (material_shapes.h): analytic texel coverage of rectangles (exact) and ellipses
//    (closed-form circle-rectangle area in the ellipse frame), composited in a fixed order,
//    A <- A (1 - c) + a c and H <- H (1 - c) + h c: a partly covered texel gets the average
//    albedo and the coverage-weighted height; where a texel holds many objects the drawing
//    fades into the layer's expected values;
//  - smooth fields (ripples, relief bumps) are point-sampled or averaged analytically.
// Heights are world z (m) with 0 the nominal ground; minHeight()/maxHeight() are true bounds.
// World axes: crop rows run along y (the direction of travel of seed 001's lathe, and of
// the robot along a row); x is across the rows.

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "agrivo/sim/material.h"
#include "agrivo/sim/material_noise.h"

namespace agrivo::sim {

/// Seed 000's lab floor (figs. 11-12): small tape squares on a 15.24 cm grid over a light,
/// slightly mottled floor. Mark (k, m) is centred at (k grid_m, m grid_m) (+ jitter).
struct TapeFloorParams {
  double grid_m = 0.1524;             ///< spacing of the tape marks along x and y (m)
  double tape_size_m = 0.025;         ///< edge of each square mark (m)
  double jitter_m = 0.0;              ///< random offset of each mark from its grid node (m), >= 0
  double tape_albedo = 0.08;          ///< linear albedo of the tape (-)
  double floor_albedo = 0.55;         ///< mean linear albedo of the floor (-)
  double mottle_amplitude = 0.03;     ///< amplitude of the floor's large mottling (albedo units)
  double mottle_wavelength_m = 0.08;  ///< coarsest mottling wavelength (m)
  double grain_amplitude = 0.01;      ///< amplitude of the floor's fine grain (albedo units)
  double grain_wavelength_m = 0.002;  ///< wavelength of the fine grain (m)
  double tape_thickness_m = 1.5e-4;   ///< height of the tape above the floor (m)
};

/// Seed 000's low-contrast concrete (fig. 14): fine aggregate speckle, low contrast, a few
/// darker stains.
struct ConcreteParams {
  double albedo = 0.38;                 ///< mean linear albedo (-)
  double mottle_amplitude = 0.02;       ///< large-scale mottling amplitude (albedo units)
  double mottle_wavelength_m = 0.25;    ///< coarsest mottling wavelength (m)
  double speckle_amplitude = 0.015;     ///< fine aggregate noise amplitude (albedo units)
  double speckle_wavelength_m = 0.004;  ///< aggregate noise wavelength (m)
  double aggregate_per_m2 = 3000.0;     ///< density of visible aggregate grains (1/m^2)
  double aggregate_size_m = 0.003;      ///< largest aggregate grain diameter (m)
  double aggregate_contrast = 0.06;     ///< albedo offset range of the grains (albedo units)
  double stain_depth = 0.12;            ///< relative darkening inside a stain (-), in [0, 1)
  double stain_wavelength_m = 0.8;      ///< size scale of the stains (m)
  double roughness_m = 3e-4;            ///< surface height noise amplitude (m)
};

/// Seed 000's sand (fig. 15): fine grain, wind/rake ripples, very low contrast.
struct SandParams {
  double albedo = 0.48;                ///< mean linear albedo (-)
  double grain_amplitude = 0.02;       ///< grain noise amplitude (albedo units)
  double grain_wavelength_m = 0.0015;  ///< grain noise wavelength (m)
  double mottle_amplitude = 0.012;     ///< large-scale albedo variation (albedo units)
  double ripple_wavelength_m = 0.07;   ///< ripple crest spacing (m)
  double ripple_height_m = 0.003;      ///< ripple amplitude (half peak-to-peak) (m)
  double ripple_albedo = 0.01;         ///< albedo amplitude of the ripples (crests lighter) (-)
  double ripple_warp = 0.35;           ///< phase warp of the crests (ripple periods)
  double roughness_m = 5e-4;           ///< small height noise amplitude (m)
};

/// Seed 000's gravel (fig. 16): stones 5-30 mm on a jittered cellular grid, each with its own
/// albedo and a dome height, over darker gaps.
struct GravelParams {
  double min_stone_m = 0.005;     ///< smallest stone diameter (m)
  double max_stone_m = 0.030;     ///< largest stone diameter (m)
  double stones_per_m2 = 5500.0;  ///< stone density (1/m^2)
  double min_aspect = 0.6;        ///< smallest minor/major axis ratio of a stone (-)
  double gap_albedo = 0.10;       ///< albedo of the gaps between stones (-)
  double min_albedo = 0.22;       ///< darkest stone albedo (-)
  double max_albedo = 0.60;       ///< lightest stone albedo (-)
  double dome_ratio = 0.45;       ///< stone dome height / minor semi-axis (-)
  double max_dome_m = 0.006;      ///< cap on a stone's dome height (m)
  double rim_shade = 0.25;        ///< relative albedo drop from a stone's centre to its rim (-)
};

/// Tilled soil: clods (1-3 cm relief), small stones and darker moist patches.
struct SoilParams {
  double albedo = 0.16;                ///< mean linear albedo of the soil (-)
  double texture_amplitude = 0.04;     ///< albedo noise amplitude (albedo units)
  double texture_wavelength_m = 0.05;  ///< coarsest albedo-noise wavelength (m)
  double moist_depth = 0.35;           ///< relative darkening of moist patches (-), in [0, 1)
  double moist_wavelength_m = 0.5;     ///< size scale of the moist patches (m)
  double clods_per_m2 = 2500.0;        ///< clod density (1/m^2); tilled soil is crumbly
  double min_clod_m = 0.004;           ///< smallest clod diameter (m)
  double max_clod_m = 0.03;            ///< largest clod diameter (m)
  double min_clod_height_m = 0.003;    ///< lowest clod top (m)
  double max_clod_height_m = 0.015;    ///< highest clod top (m)
  double stones_per_m2 = 400.0;        ///< small stone density (1/m^2)
  double max_stone_m = 0.015;          ///< largest small-stone diameter (m)
  double roughness_m = 0.004;          ///< amplitude of the soil's own height noise (m)
};

/// Sugar-beet plants in rows along y (seed 001, fig. 8): rosettes of bright elliptic leaves
/// 3-8 cm above the soil.
struct SugarBeetParams {
  double row_spacing_m = 0.5;       ///< distance between rows (x) (m)
  double row_offset_m = 0.25;       ///< x of a row line (rows at row_offset + k row_spacing) (m)
  double plant_spacing_m = 0.2;     ///< distance between plants along a row (m)
  double emergence = 0.9;           ///< probability that a plant position holds a plant (-)
  double position_jitter_m = 0.02;  ///< random offset of each plant (m)
  int min_leaves = 5;               ///< fewest leaves per plant (-)
  int max_leaves = 9;               ///< most leaves per plant (-)
  double min_leaf_length_m = 0.04;  ///< shortest leaf (m)
  double max_leaf_length_m = 0.09;  ///< longest leaf (m)
  double leaf_width_ratio = 0.55;   ///< leaf width / length (-)
  double min_leaf_height_m = 0.03;  ///< lowest leaf above the soil (m)
  double max_leaf_height_m = 0.08;  ///< highest leaf above the soil (m)
  double min_leaf_albedo = 0.36;    ///< darkest leaf albedo (-)
  double max_leaf_albedo = 0.55;    ///< lightest leaf albedo (-)
};

/// Dense grass: thin blades (high-frequency anisotropic texture), 2-5 cm high.
struct GrassParams {
  double ground_albedo = 0.07;        ///< albedo of the ground between blades (-)
  double blades_per_m2 = 40000.0;     ///< blade density (1/m^2)
  double min_blade_length_m = 0.02;   ///< shortest visible blade (m)
  double max_blade_length_m = 0.05;   ///< longest visible blade (m)
  double min_blade_width_m = 0.0015;  ///< narrowest blade (m)
  double max_blade_width_m = 0.003;   ///< widest blade (m)
  double lean_spread_rad = 0.9;       ///< blade angles spread +- this around the lean (rad)
  double min_height_m = 0.02;         ///< lowest blade (m)
  double max_height_m = 0.05;         ///< highest blade (m)
  double min_albedo = 0.10;           ///< darkest blade (-)
  double max_albedo = 0.32;           ///< lightest blade (-)
};

/// Sparse small weeds of varied shapes (rosettes, grass-like tufts, round-leaved).
struct WeedParams {
  double weeds_per_m2 = 30.0;   ///< weed density (1/m^2)
  double min_size_m = 0.02;     ///< smallest plant radius (m)
  double max_size_m = 0.06;     ///< largest plant radius (m)
  double min_height_m = 0.005;  ///< lowest leaf (m)
  double max_height_m = 0.03;   ///< highest leaf (m)
  double min_albedo = 0.22;     ///< darkest leaf (-)
  double max_albedo = 0.45;     ///< lightest leaf (-)
};

/// Seed 001's lathe reference texture (fig. 7): a light background with dark dots.
struct LatheDotsParams {
  double background_albedo = 0.75;   ///< paper albedo (-)
  double dot_albedo = 0.06;          ///< dot albedo (-)
  double dot_spacing_m = 0.012;      ///< jittered-grid cell of the dots (m)
  double min_dot_radius_m = 0.0015;  ///< smallest dot radius (m)
  double max_dot_radius_m = 0.0035;  ///< largest dot radius (m)
  double dot_probability = 0.8;      ///< probability that a cell holds a dot (-)
  double paper_noise = 0.01;         ///< amplitude of the background's noise (albedo units)
};

/// A field scene: soil or grass ground, optional weeds, optional sugar-beet rows.
struct FieldParams {
  bool grass_ground = false;  ///< ground is grass (else tilled soil)
  bool weeds = false;         ///< add weeds
  bool sugar_beet = false;    ///< add sugar-beet rows
  SoilParams soil;            ///< the soil (also under the grass blades)
  GrassParams grass;          ///< the grass, when grass_ground
  WeedParams weed;            ///< the weeds, when weeds
  SugarBeetParams beet;       ///< the beet rows, when sugar_beet
};

/// A photo tiled over the plane by texture bombing.
struct PhotoParams {
  double metres_per_pixel = 5e-4;    ///< ground size of one photo pixel (m)
  double patch_fraction = 0.6;       ///< patch (bombing cell) size / shorter photo side (-)
  bool random_rotation = true;       ///< rotate patches by random angles (else by k 90 deg)
  bool random_flip = true;           ///< mirror half of the patches
  double height_per_albedo_m = 0.0;  ///< height = (albedo - mean) * this (m) (0: flat)
};

/// One smooth bump of the relief layer (a hole if amplitude < 0).
struct Bump {
  double x = 0.0;             ///< centre x (m)
  double y = 0.0;             ///< centre y (m)
  double radius_m = 0.1;      ///< Gaussian sigma, or the cosine bump's support radius (m)
  double amplitude_m = 0.05;  ///< height at the centre (m); negative: a hole
  bool cosine = false;        ///< raised-cosine bump (compact support) instead of a Gaussian
};

/// An axis-aligned flat block (step) of the relief layer (seed 001's reference track 2).
struct Block {
  double x0 = 0.0, y0 = 0.0;  ///< lower corner (m)
  double x1 = 0.1, y1 = 0.1;  ///< upper corner (m)
  double height_m = 0.02;     ///< height of its top above the surroundings (m)
};

/// Large-scale relief added to a material's height (and optionally its albedo).
/// h_relief = ramp + bumps + random bumps + blocks; albedo *= 1 + albedo_per_m * h_relief.
struct ReliefParams {
  double ramp_gradient_x = 0.0;           ///< slope dh/dx of the ramp (-)
  double ramp_gradient_y = 0.0;           ///< slope dh/dy of the ramp (-)
  double ramp_x0 = -1.0, ramp_x1 = 1.0;   ///< x range over which the ramp rises (m)
  double ramp_y0 = -1.0, ramp_y1 = 1.0;   ///< y range over which the ramp rises (m)
  std::vector<Bump> bumps;                ///< explicit holes and mounds
  std::vector<Block> blocks;              ///< explicit flat blocks
  double random_bump_spacing_m = 0.0;     ///< jittered cell of random cosine bumps (m); 0: none
  double random_bump_amplitude_m = 0.02;  ///< random bumps' amplitude, in [-a, a] (m)
  double albedo_per_m = 0.0;              ///< relative albedo change per metre of relief (1/m)
};

/// Seed 001's "uneven" flower box: about three bigger holes (and a smaller mound) in a box.
struct UnevenBoxParams {
  double x0 = -0.15, y0 = 0.0;   ///< box lower corner (m)
  double x1 = 0.15, y1 = 0.7;    ///< box upper corner (m): 700 mm along y
  int holes = 3;                 ///< number of bigger holes
  double peak_to_peak_m = 0.09;  ///< deepest hole depth (~ the peak-to-peak relief) (m)
  double min_radius_m = 0.06;    ///< smallest hole sigma (m)
  double max_radius_m = 0.12;    ///< largest hole sigma (m)
  double mound_fraction = 0.3;   ///< the mound's height / peak_to_peak (-)
  double albedo_per_m = 1.5;     ///< relative albedo change per metre: holes darker (1/m)
  /// A box with area, 0..kMaxHoles holes, radii 0 < min <= max, a depth >= 0 and finite values.
  bool Check(std::string* why = nullptr) const;
  static constexpr int kMaxHoles = 1000;
};

/// Factory parameters: a named material and its relief.
struct MaterialSpec {
  std::string name = "soil";   ///< one of materialNames()
  std::uint64_t seed = 0;      ///< random seed
  bool uneven = false;         ///< add the seed-001 uneven-box relief
  UnevenBoxParams uneven_box;  ///< the uneven relief, when uneven
};

// ---- factories ----

MaterialPtr makeTapeFloor(const TapeFloorParams& params, std::uint64_t seed);
MaterialPtr makeConcrete(const ConcreteParams& params, std::uint64_t seed);
MaterialPtr makeSand(const SandParams& params, std::uint64_t seed);
MaterialPtr makeGravel(const GravelParams& params, std::uint64_t seed);
MaterialPtr makeLatheDots(const LatheDotsParams& params, std::uint64_t seed);
/// Soil, grass, weeds, sugar beet and their combinations; name() reflects the layers.
MaterialPtr makeField(const FieldParams& params, std::uint64_t seed);

/// A photo (8-bit gray or BGR, as cv::imread gives it) tiled without visible repetition by
/// texture bombing: a jittered grid of cells, each showing a patch of the photo at a random
/// offset, rotation and flip, blended with smooth weights (w = cos^2 of the distance to the
/// cell's centre over the cell size, reaching one cell out) in a variance-preserving way
/// (mean + sum w (s - mean) / sqrt(sum w^2)). 8-bit values become linear albedo through the
/// sRGB curve (colour: linear luminance, Rec. 709). Band-limited by trilinear sampling of the
/// photo's own mip pyramid at the texel's footprint.
MaterialPtr makePhotoMaterial(const cv::Mat& photo, const PhotoParams& params, std::uint64_t seed);
MaterialPtr makePhotoMaterial(const cv::Mat& photo, double metres_per_pixel, std::uint64_t seed);

/// base with a relief layer added to its height (and albedo).
/// name() is name, or base->name() + "_relief" when name is empty.
MaterialPtr makeRelief(MaterialPtr base, const ReliefParams& params, std::uint64_t seed,
                       const std::string& name = "");
/// The relief of seed 001's uneven boxes (holes at random places in the box).
ReliefParams unevenBoxRelief(const UnevenBoxParams& params, std::uint64_t seed);

/// A calibration chessboard lying face up on the ground (agrivo::calib's board frame, see
/// calib/board.h): `cols` x `rows` inner corners of pitch square_m, a white margin around the
/// squares, over a background material. Point (i, j) of the board is at world
/// origin + i s e_x + j s e_y with e_x = (cos yaw, sin yaw), e_y = (sin yaw, -cos yaw) (e_x
/// turned clockwise seen from above: the board frame's z points down into the ground), at
/// height thickness_m; the square diagonally outside point 0 is black.
struct ChessboardParams {
  int cols = 9;                  ///< inner corners along the board's x (-), >= 2
  int rows = 6;                  ///< inner corners along the board's y (-), >= 2
  double square_m = 0.05;        ///< square edge (m), > 0
  double margin_m = 0.03;        ///< white margin around the squares (m), >= 0
  double origin_x = 0.0;         ///< world x of inner corner 0 (m)
  double origin_y = 0.0;         ///< world y of inner corner 0 (m)
  double yaw = 0.0;              ///< direction of the board's x axis from world x (rad)
  double thickness_m = 0.0;      ///< height of the board's printed face above the ground (m)
  double black_albedo = 0.04;    ///< albedo of the black squares (-)
  double white_albedo = 0.80;    ///< albedo of the white squares and the margin (-)
};

/// The chessboard over `background` (null: a uniform grey ground of albedo 0.3). Box-filtered:
/// the texel square is taken aligned with the board's axes (exact for yaw a multiple of
/// 90 deg, area-preserving otherwise), and the checker's coverage is integrated in closed form
/// (the square wave's integral is a triangle wave). Throws InvalidArgument on bad parameters.
MaterialPtr makeChessboard(const ChessboardParams& params, MaterialPtr background = nullptr);

/// By name: "tape_floor", "concrete", "sand", "gravel", "soil", "sugar_beet",
/// "sugar_beet_grass", "sugar_beet_weeds", "grass", "weeds", "lathe_dots" with default
/// parameters; a suffix "_uneven" adds the uneven-box relief. Throws InvalidArgument for an
/// unknown name ("photo" needs makePhotoMaterial).
MaterialPtr makeMaterial(const std::string& name, std::uint64_t seed);
MaterialPtr makeMaterial(const MaterialSpec& spec);
/// The names makeMaterial() accepts (without the "_uneven" variants).
std::vector<std::string> materialNames();

/// 8-bit sRGB value to linear reflectance in [0, 1].
double srgbToLinear(double v8);

}  // namespace agrivo::sim
