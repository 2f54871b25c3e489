agrivo_add_test(test_geometry SOURCES test_se3.cpp test_se2.cpp test_trajectory.cpp DEPS agrivo::geometry)
