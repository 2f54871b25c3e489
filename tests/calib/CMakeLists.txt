# Calibration: intrinsics and stereo on OpenCV's real chessboard images (published answers),
# camera-to-ground on simulated boards (known T_BS), and the calibrate CLI.
if(NOT TARGET agrivo::calib)
  return()
endif()
agrivo_add_test(test_calib_board SOURCES test_board.cpp test_intrinsics.cpp test_stereo.cpp
  DEPS agrivo::calib agrivo::camera opencv_imgcodecs opencv_imgproc opencv_calib3d
  LABELS calib)
if(TARGET opencv_aruco)
  target_link_libraries(test_calib_board PRIVATE opencv_aruco)
  target_compile_definitions(test_calib_board PRIVATE AGRIVO_TEST_HAVE_ARUCO=1)
endif()
agrivo_add_test(test_calib_ground SOURCES test_ground.cpp
  DEPS agrivo::calib agrivo::sim opencv_imgproc
  LABELS calib)
# The calibrate command as a user runs it (needs the CLI in the build).
if(TARGET agrivo)
  agrivo_add_test(test_calib_cli SOURCES test_cli_calibrate.cpp
    DEPS agrivo::calib agrivo::io agrivo::sim opencv_imgcodecs opencv_imgproc
    LABELS calib)
  target_compile_definitions(test_calib_cli PRIVATE AGRIVO_CLI_PATH="$<TARGET_FILE:agrivo>")
  add_dependencies(test_calib_cli agrivo)
endif()
# Whole simulated drives with the mono odometer (Release only: label acceptance).
if(TARGET agrivo)
  agrivo_add_test(test_calib_drive SOURCES test_drive.cpp
    DEPS agrivo::calib agrivo::sim agrivo::io opencv_imgproc
    LABELS acceptance)
  target_compile_definitions(test_calib_drive PRIVATE AGRIVO_CLI_PATH="$<TARGET_FILE:agrivo>")
  add_dependencies(test_calib_drive agrivo)
endif()
# Real KITTI frames (../shared/data/kitti): camera height and tilt fitted on one pair with its
# ground truth, the other pairs measured with them (skipped when the data is missing).
agrivo_add_test(test_calib_kitti SOURCES test_calib_kitti.cpp
  DEPS agrivo::calib agrivo::camera agrivo::io opencv_imgcodecs
  LABELS calib)
if(TARGET agrivo)
  target_compile_definitions(test_calib_kitti PRIVATE AGRIVO_CLI_PATH="$<TARGET_FILE:agrivo>")
  add_dependencies(test_calib_kitti agrivo)
endif()
