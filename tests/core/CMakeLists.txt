agrivo_add_test(test_core SOURCES test_time.cpp test_error.cpp DEPS agrivo::core)
