# The mono ground-plane odometer (seed 000): quick tests, and the acceptance runs over the
# simulated seed-000 scenarios (label acceptance: Release only, skipped under ASan).
agrivo_add_test(test_mono_ground SOURCES test_mono_ground.cpp
                DEPS agrivo::odometry agrivo::io agrivo::sim opencv_imgproc)
agrivo_add_test(test_mono_acceptance SOURCES test_mono_acceptance.cpp
                DEPS agrivo::odometry agrivo::io agrivo::sim
                LABELS acceptance)
# Real KITTI frame pairs (../shared/data/kitti): the mounting fitted on one pair (calib), the
# odometer run on the others (label real; skipped when the data is missing).
if(TARGET agrivo::calib)
  agrivo_add_test(test_mono_kitti SOURCES test_mono_kitti.cpp
                  DEPS agrivo::odometry agrivo::calib agrivo::camera agrivo::io opencv_imgcodecs
                  LABELS real)
endif()
