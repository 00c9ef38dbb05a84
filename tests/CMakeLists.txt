add_library(df3d_testing STATIC testing/testing.cc)
target_include_directories(df3d_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/testing)
target_link_libraries(df3d_testing PUBLIC GTest::gtest PRIVATE df3d_warnings)

df3d_test(util parse LIBS df3d_util)
df3d_test(util atomic_file LIBS df3d_util)
df3d_test(util progress LIBS df3d_util)
df3d_test(geometry camera LIBS df3d_geometry)
df3d_test(geometry triangulation LIBS df3d_geometry)
df3d_test(geometry skeleton_rig LIBS df3d_io)
df3d_test(io csv_points LIBS df3d_io)
df3d_test(io calibration LIBS df3d_io)
df3d_test(io npy LIBS df3d_io)
df3d_test(io config LIBS df3d_io)
df3d_test(io manifest LIBS df3d_io)
df3d_test(io experiment LIBS df3d_io opencv_imgcodecs)
df3d_test(cli cli LIBS df3d_cli)
df3d_test(cli calibrate_cli LIBS df3d_cli nlohmann_json::nlohmann_json)
df3d_test(cli embed_cli LIBS df3d_cli df3d_synth)

# The executable itself, as a user runs it on the real sample.
add_test(NAME cli.df3d_info_on_sample
         COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/df3d_info_test.sh $<TARGET_FILE:df3d> ${DF3D_SAMPLE_DIR})
set_tests_properties(cli.df3d_info_on_sample PROPERTIES SKIP_RETURN_CODE 77)

df3d_test(synth behaviour LIBS df3d_synth)
df3d_test(synth synth LIBS df3d_synth opencv_imgcodecs)

df3d_test(calibrate costs LIBS df3d_geometry Ceres::ceres)
target_include_directories(calibrate_costs_test PRIVATE ${CMAKE_SOURCE_DIR}/src/calibrate)
df3d_test(calibrate calibrate LIBS df3d_calibrate df3d_synth nlohmann_json::nlohmann_json)
df3d_test(correct correct LIBS df3d_correct df3d_synth)

df3d_test(embed tsne LIBS df3d_embed)
target_include_directories(embed_tsne_test PRIVATE ${CMAKE_SOURCE_DIR}/src/embed)
df3d_test(embed watershed LIBS df3d_embed)
df3d_test(embed wavelet LIBS df3d_embed)
df3d_test(embed joint_angles LIBS df3d_embed df3d_synth)
df3d_test(embed embed LIBS df3d_embed df3d_synth)
target_compile_definitions(embed_watershed_test PRIVATE DF3D_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

if(DF3D_WITH_TORCH)
  # The Python reference networks, made once before the pose2d tests that read them.
  set(DF3D_POSE2D_REFERENCE ${CMAKE_BINARY_DIR}/pose2d-reference)
  add_test(NAME pose2d.reference
           COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/pose2d/make_reference.py ${DF3D_POSE2D_REFERENCE})
  set_tests_properties(pose2d.reference PROPERTIES FIXTURES_SETUP pose2d_reference)
  df3d_test(pose2d peaks LIBS df3d_pose2d)
  df3d_test(pose2d training_data LIBS df3d_pose2d opencv_imgproc)
  df3d_test(pose2d detector LIBS df3d_pose2d fmt::fmt PROPERTIES FIXTURES_REQUIRED pose2d_reference)
  df3d_test(pose2d pose2d LIBS df3d_pose2d fmt::fmt opencv_imgcodecs opencv_imgproc
            PROPERTIES FIXTURES_REQUIRED pose2d_reference)
  df3d_test(cli pose2d_cli LIBS df3d_cli nlohmann_json::nlohmann_json)
  foreach(t pose2d_detector_test pose2d_pose2d_test)
    target_include_directories(${t} PRIVATE ${CMAKE_SOURCE_DIR}/tests/pose2d)
    target_compile_definitions(${t} PRIVATE DF3D_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                            DF3D_POSE2D_REFERENCE="${DF3D_POSE2D_REFERENCE}")
  endforeach()
endif()

df3d_test(pipeline runner LIBS df3d_pipeline)
df3d_test(pipeline forked LIBS df3d_pipeline)
df3d_test(report report LIBS df3d_report df3d_synth opencv_imgcodecs opencv_imgproc opencv_videoio
          nlohmann_json::nlohmann_json)
df3d_test(cli run_cli LIBS df3d_cli df3d_pipeline nlohmann_json::nlohmann_json)
target_compile_definitions(cli_run_cli_test PRIVATE DF3D_EXECUTABLE="$<TARGET_FILE:df3d>")
add_dependencies(cli_run_cli_test df3d)
df3d_test(exchange exchange LIBS df3d_exchange PkgConfig::HDF5)
df3d_test(exchange nwb LIBS df3d_exchange df3d_embed PkgConfig::HDF5)

df3d_test(capture frame_sync LIBS df3d_capture)
df3d_test(capture avi_writer LIBS df3d_capture opencv_imgcodecs opencv_imgproc opencv_videoio)
target_include_directories(capture_avi_writer_test PRIVATE ${CMAKE_SOURCE_DIR}/src/capture)
df3d_test(capture frame_writer LIBS df3d_capture opencv_imgcodecs opencv_videoio)
df3d_test(capture arduino LIBS df3d_capture)
df3d_test(capture capture LIBS df3d_capture nlohmann_json::nlohmann_json opencv_videoio)
df3d_test(cli capture_cli LIBS df3d_cli nlohmann_json::nlohmann_json)
add_test(NAME capture.gv_cameras COMMAND ${CMAKE_SOURCE_DIR}/tests/capture/gv_cameras_test.sh $<TARGET_FILE:df3d>)
set_tests_properties(capture.gv_cameras PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
