# seed 001's lathe run over a real photograph of gravel (a CC0 photo from ../shared/data),
# tiled over the ground without visible repetition.
#   build/bin/agrivo simulate examples/scenarios/lathe-photo-gravel.yaml -o build/example/photo
base: lathe-soil-flat
name: lathe-photo-gravel
description: "seed 001 lathe, 70 steps of 10 mm, over a photo texture of gravel (0.5 mm per pixel)"
scene:
  ground:
    material: photo
    photo: ../../../shared/data/textures/skimage-cc0/gravel.png   # relative to this file
    photo_metres_per_pixel: 0.0005
