# Camera models, undistortion maps, ground plane and homographies, stereo rigs. Compared with
# OpenCV (projectPoints, initUndistortRectifyMap, stereoRectify) and with the published numbers
# of OpenCV's homography tutorial on its own chessboard images (shared/data/opencv).
agrivo_add_test(test_camera
  SOURCES test_camera_model.cpp test_undistort.cpp test_ground_plane.cpp
          test_homography_tutorial.cpp test_stereo_rig.cpp
  DEPS agrivo::camera opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d)
