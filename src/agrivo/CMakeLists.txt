# Modules, in dependency order (each may use only those above it):
#   core      -> checks, errors, time stamps, image views
#   geometry  -> SE(2)/SE(3) poses, trajectories, alignment (Eigen)
#   camera    -> camera models, ground plane, stereo rigs (Eigen, OpenCV core/calib3d)
#   sim       -> ground-scene simulator: materials, terrain, rendering, sensor (no file access)
#   odometry  -> mono ground-plane and downward stereo odometers (no file access, no printing)
#   calib     -> camera, stereo and camera-to-ground calibration (OpenCV calib3d; no file access)
#   io        -> the only module that touches files: calibrations, sequences, trajectories
#   eval      -> association, ATE/RPE, KITTI metric (no file access)
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(camera)
add_subdirectory(sim)
add_subdirectory(odometry)
add_subdirectory(calib)
add_subdirectory(io)
add_subdirectory(eval)
