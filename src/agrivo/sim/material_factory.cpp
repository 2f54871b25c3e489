// Materials by name, with the defaults of the two seed papers.

#include <string_view>

#include "agrivo/core/error.h"
#include "agrivo/sim/material_library.h"

namespace agrivo::sim {
namespace {

constexpr std::string_view kUnevenSuffix = "_uneven";

// Seed 001's beds were flattened by hand before sowing: smaller, lower clods.
SoilParams flattenedSoil() {
  SoilParams s;
  s.clods_per_m2 = 150.0;
  s.min_clod_m = 0.012;
  s.max_clod_m = 0.06;
  s.stones_per_m2 = 60.0;
  s.texture_amplitude = 0.025;
  s.texture_wavelength_m = 0.12;
  s.min_clod_height_m = 0.004;
  s.max_clod_height_m = 0.012;
  s.roughness_m = 0.003;
  return s;
}

MaterialPtr makeBase(const std::string& name, std::uint64_t seed) {
  if (name == "tape_floor") return makeTapeFloor({}, seed);
  if (name == "concrete") return makeConcrete({}, seed);
  if (name == "sand") return makeSand({}, seed);
  if (name == "gravel") return makeGravel({}, seed);
  if (name == "lathe_dots") return makeLatheDots({}, seed);
  FieldParams f;
  if (name == "soil") return makeField(f, seed);
  if (name == "grass") {
    f.grass_ground = true;
    return makeField(f, seed);
  }
  f.soil = flattenedSoil();
  if (name == "weeds") {
    f.weeds = true;
    return makeField(f, seed);
  }
  if (name == "sugar_beet") {
    f.sugar_beet = true;
    return makeField(f, seed);
  }
  if (name == "sugar_beet_grass") {
    f.sugar_beet = true;
    f.grass_ground = true;
    return makeField(f, seed);
  }
  if (name == "sugar_beet_weeds") {
    f.sugar_beet = true;
    f.weeds = true;
    return makeField(f, seed);
  }
  if (name == "photo") {
    throw InvalidArgument("material \"photo\" needs a picture: use makePhotoMaterial()");
  }
  throw InvalidArgument("unknown material \"" + name + "\"");
}

}  // namespace

MaterialPtr makeMaterial(const MaterialSpec& spec) {
  std::string base = spec.name;
  bool uneven = spec.uneven;
  if (base.size() > kUnevenSuffix.size() && base.ends_with(kUnevenSuffix)) {
    base.resize(base.size() - kUnevenSuffix.size());
    uneven = true;
  }
  MaterialPtr m = makeBase(base, spec.seed);
  if (!uneven) return m;
  return makeRelief(m, unevenBoxRelief(spec.uneven_box, spec.seed), spec.seed,
                    base + std::string(kUnevenSuffix));
}

MaterialPtr makeMaterial(const std::string& name, std::uint64_t seed) {
  MaterialSpec spec;
  spec.name = name;
  spec.seed = seed;
  return makeMaterial(spec);
}

std::vector<std::string> materialNames() {
  return {"tape_floor",       "concrete",         "sand",  "gravel", "soil",      "sugar_beet",
          "sugar_beet_grass", "sugar_beet_weeds", "grass", "weeds",  "lathe_dots"};
}

}  // namespace agrivo::sim
