agrivo_add_test(test_sim_render SOURCES test_renderer.cpp test_sensor.cpp test_ground_raster.cpp test_packet_march.cpp
                        test_lanes.cpp
                DEPS agrivo::sim opencv_imgproc opencv_video)
