# The io module: calibration files (real EuRoC and OpenCV files, round trips, bad files) and
# image sequences (the real EuRoC folder; synthetic ASL, KITTI, folder and video sequences
# made in the scratch folder).
agrivo_add_test(test_io
  SOURCES test_calibration_io.cpp test_sequence.cpp
  DEPS agrivo::io opencv_core opencv_imgcodecs opencv_videoio)
