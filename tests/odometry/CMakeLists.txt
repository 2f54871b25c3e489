# Tests of the odometers' common types (results, motion since a mark).
agrivo_add_test(test_odometry_types SOURCES test_odometry_types.cpp DEPS agrivo::odometry)
