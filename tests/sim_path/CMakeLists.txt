# Tests of the simulator's vehicle paths (agrivo::sim::VehiclePath).
agrivo_add_test(test_sim_path SOURCES test_vehicle_path.cpp DEPS agrivo::sim)
