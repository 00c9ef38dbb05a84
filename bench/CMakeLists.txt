# One benchmark program or script per stage; each prints a table (see bench/RESULTS.md).
add_executable(df3d_io_bench io_bench.cc)
target_link_libraries(df3d_io_bench PRIVATE df3d_io df3d_warnings)

add_executable(df3d_calibrate_bench calibrate_bench.cc)
target_link_libraries(df3d_calibrate_bench PRIVATE df3d_calibrate df3d_synth df3d_warnings)

add_executable(df3d_correct_bench correct_bench.cc)
target_link_libraries(df3d_correct_bench PRIVATE df3d_correct df3d_synth df3d_warnings)

add_executable(df3d_embed_bench embed_bench.cc)
target_link_libraries(df3d_embed_bench PRIVATE df3d_embed df3d_synth df3d_warnings)

add_executable(df3d_wavelet_bench wavelet_bench.cc)
target_link_libraries(df3d_wavelet_bench PRIVATE df3d_embed df3d_warnings)

if(DF3D_WITH_TORCH)
  add_executable(df3d_pose2d_bench pose2d_bench.cc)
  target_link_libraries(df3d_pose2d_bench PRIVATE df3d_pose2d df3d_warnings fmt::fmt)
endif()

add_executable(df3d_capture_bench capture_bench.cc)
target_link_libraries(df3d_capture_bench PRIVATE df3d_capture df3d_warnings fmt::fmt)

add_executable(df3d_tsne_bench tsne_bench.cc)
target_link_libraries(df3d_tsne_bench PRIVATE df3d_embed df3d_warnings)

add_executable(df3d_render_bench render_bench.cc)
target_link_libraries(df3d_render_bench PRIVATE df3d_synth df3d_warnings opencv_imgcodecs)
