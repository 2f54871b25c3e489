# The mono ground-plane odometer (seed 000): quick tests, and the acceptance runs over the
# simulated seed-000 scenarios (label acceptance: Release only, skipped under ASan).
agrivo_add_test(test_mono_ground SOURCES test_mono_ground.cpp
                DEPS agrivo::odometry agrivo::io agrivo::sim opencv_imgproc)
agrivo_add_test(test_mono_acceptance SOURCES test_mono_acceptance.cpp
                DEPS agrivo::odometry agrivo::io agrivo::sim
                LABELS acceptance)
