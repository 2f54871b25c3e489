# The downward stereo odometer (seed 001): matching helpers, options and their YAML, the
# odometer on fast flat simulated scenes; the seed's sequences under LABELS acceptance.
agrivo_add_test(test_stereo_match SOURCES test_stereo_match.cpp DEPS agrivo::odometry opencv_core opencv_imgproc)
agrivo_add_test(test_stereo_down_config SOURCES test_stereo_down_config.cpp DEPS agrivo::io agrivo::odometry)
agrivo_add_test(test_stereo_down SOURCES test_stereo_down.cpp
                DEPS agrivo::odometry agrivo::sim agrivo::camera opencv_imgproc)
agrivo_add_test(test_stereo_down_acceptance SOURCES test_stereo_down_acceptance.cpp
                DEPS agrivo::odometry agrivo::sim agrivo::camera LABELS acceptance)
agrivo_add_test(test_stereo_down_real SOURCES test_stereo_down_real.cpp
                DEPS agrivo::odometry agrivo::io agrivo::camera opencv_imgcodecs opencv_imgproc)
# Sugar Beets 2016 (../shared/data/sugarbeets-bonirob): mono-downward speed vs RTK, heading.
agrivo_add_test(test_stereo_down_sugarbeets SOURCES test_stereo_down_sugarbeets.cpp
                DEPS agrivo::odometry agrivo::camera opencv_imgcodecs opencv_imgproc LABELS real)
