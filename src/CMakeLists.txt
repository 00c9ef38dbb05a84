# One library per module of ARCHITECTURE.md, layered bottom-up; heavy dependencies stay private
# to the module that needs them (libtorch: pose2d only).

# --- util: errors, logging, progress, atomic writes, hashing --------------------
add_library(df3d_util STATIC
  util/atomic_file.cc util/hash.cc util/interrupt.cc util/log.cc util/parallel.cc util/parse.cc util/progress.cc
  util/version.cc)
target_include_directories(df3d_util PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_compile_definitions(df3d_util PRIVATE DF3D_VERSION="${PROJECT_VERSION}")
target_link_libraries(df3d_util PUBLIC fmt::fmt Threads::Threads PRIVATE spdlog::spdlog df3d_warnings)

# --- geometry: camera model, rig, skeleton ---------------------------------------
add_library(df3d_geometry STATIC geometry/camera.cc geometry/rig.cc geometry/skeleton.cc
  geometry/ring.cc geometry/triangulation.cc)
target_link_libraries(df3d_geometry PUBLIC df3d_util Eigen3::Eigen PRIVATE df3d_warnings)

# --- io: experiment folder, file formats, configs --------------------------------
# configs/*.toml are compiled in, so df3d finds its defaults wherever it runs.
file(GLOB DF3D_CONFIG_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/*.toml)
# An edited config re-runs CMake, so the built-in copies never go stale.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${DF3D_CONFIG_FILES})
set(DF3D_BUILTIN_CONFIG_ENTRIES "")
foreach(config_file ${DF3D_CONFIG_FILES})
  get_filename_component(config_name ${config_file} NAME)
  file(READ ${config_file} config_text)
  string(APPEND DF3D_BUILTIN_CONFIG_ENTRIES
         "    {\"${config_name}\", R\"df3d_config(${config_text})df3d_config\"},\n")
endforeach()
configure_file(io/builtin_configs.h.in ${CMAKE_BINARY_DIR}/generated/builtin_configs.h @ONLY)

add_library(df3d_io STATIC
  io/angles.cc io/calibration.cc io/config.cc io/config_files.cc io/csv.cc io/experiment.cc
  io/capture_record.cc io/frame_reader.cc io/image_header.cc io/manifest.cc io/npy.cc io/points2d.cc io/points3d.cc
  io/toml_table.cc)
target_include_directories(df3d_io PRIVATE ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(df3d_io
  PUBLIC df3d_geometry opencv_core
  PRIVATE df3d_warnings tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json
          opencv_imgcodecs opencv_imgproc opencv_videoio)

# --- calibrate: triangulation of detections, outlier tests, bundle adjustment (Ceres) ---
add_library(df3d_calibrate STATIC
  calibrate/bundle_adjustment.cc calibrate/calibrate.cc calibrate/evaluate.cc calibrate/observations.cc
  calibrate/prune.cc
  calibrate/report.cc calibrate/triangulate.cc)
target_link_libraries(df3d_calibrate
  PUBLIC df3d_io
  PRIVATE df3d_warnings Ceres::ceres nlohmann_json::nlohmann_json)

# --- correct: pictorial structures (max-sum on the skeleton), priors, flagged frames ---
add_library(df3d_correct STATIC correct/candidates.cc correct/correct.cc correct/pictorial.cc correct/priors.cc)
target_link_libraries(df3d_correct PUBLIC df3d_io PRIVATE df3d_warnings nlohmann_json::nlohmann_json)

# --- synth: synthetic fly, behaviours, renderer (tests, demos, benchmarks) ------
add_library(df3d_synth STATIC
  synth/background.cc synth/behaviour.cc synth/defocus.cc synth/detections.cc synth/fly.cc synth/recording.cc synth/render.cc synth/scene.cc synth/sensor.cc synth/silhouette.cc
  synth/synth.cc)
target_link_libraries(df3d_synth
  PUBLIC df3d_io
  PRIVATE df3d_warnings spdlog::spdlog opencv_imgproc opencv_imgcodecs opencv_videoio)
# The renderer's per-pixel loops gain a few per cent from -O3's inlining and vectorisation; without
# errno, std::sqrt is one instruction. Neither changes a result (no -ffast-math): the images are
# byte-identical to -O2's.
target_compile_options(df3d_synth PRIVATE $<$<CONFIG:Release,RelWithDebInfo>:-O3 -fno-math-errno>)

# --- pose2d: the only module that sees libtorch ----------------------------------
if(DF3D_WITH_TORCH)
  add_library(df3d_pose2d STATIC
    pose2d/detector.cc pose2d/evaluate.cc pose2d/hourglass.cc pose2d/model_file.cc pose2d/peaks.cc
    pose2d/pose2d.cc pose2d/self_labels.cc pose2d/torch_info.cc pose2d/train.cc pose2d/training_data.cc)
  target_link_libraries(df3d_pose2d PUBLIC df3d_io
    PRIVATE df3d_warnings opencv_imgproc nlohmann_json::nlohmann_json ${TORCH_LIBRARIES})
  target_include_directories(df3d_pose2d SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
endif()

# --- embed: joint angles, wavelets, t-SNE, density, watershed (behaviour maps) ---
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3 fftw3f)
add_library(df3d_embed STATIC
  embed/affinities.cc embed/cross_products.cc embed/density.cc embed/joint_angles.cc embed/one_euro.cc embed/fftw_planner.cc embed/grid_convolution.cc embed/kernel_sums.cc
  embed/embed.cc embed/map_files.cc embed/reembed.cc embed/tsne.cc embed/vector_loops.cc embed/watershed.cc embed/wavelet.cc)
target_include_directories(df3d_embed PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/embed)
target_link_libraries(df3d_embed PUBLIC df3d_io
  PRIVATE df3d_warnings PkgConfig::FFTW3 nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs)

# --- report: df3d/report/ (HTML page, figures drawn with OpenCV, videos) ---------
add_library(df3d_report STATIC report/figures.cc report/html.cc report/plot.cc report/report.cc report/video.cc)
target_link_libraries(df3d_report PUBLIC df3d_io df3d_embed opencv_core
  PRIVATE df3d_warnings spdlog::spdlog nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs opencv_videoio)

# --- exchange: other tools' files (DeepLabCut, SLEAP, Anipose, NWB) ----------------
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET GLOBAL hdf5)
add_library(df3d_exchange STATIC exchange/dlc.cc exchange/exchange.cc exchange/h5_writer.cc exchange/nwb.cc
  exchange/nwb_session.cc exchange/sleap.cc)
target_link_libraries(df3d_exchange PUBLIC df3d_io PRIVATE df3d_warnings PkgConfig::HDF5 nlohmann_json::nlohmann_json)

# --- capture: Aravis cameras, the trigger Arduino, the frame writer --------------
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
add_library(df3d_capture STATIC capture/arduino.cc capture/aravis_camera.cc capture/avi_writer.cc capture/capture.cc
  capture/frame_sync.cc capture/frame_writer.cc capture/protocol.cc)
target_include_directories(df3d_capture PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/capture)
target_link_libraries(df3d_capture PUBLIC df3d_io
  PRIVATE df3d_warnings PkgConfig::ARAVIS spdlog::spdlog nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus
          opencv_imgcodecs)

# --- pipeline: the stage runner behind `df3d run` ---------------------------------
add_library(df3d_pipeline STATIC pipeline/experiments.cc pipeline/forked.cc pipeline/lock.cc pipeline/runner.cc
  pipeline/summary.cc)
target_link_libraries(df3d_pipeline PUBLIC df3d_io PRIVATE df3d_warnings spdlog::spdlog nlohmann_json::nlohmann_json)

# --- cli: one function per subcommand; main.cc only dispatches ------------------
add_library(df3d_cli STATIC cli/calibrate_command.cc cli/cli.cc cli/config_command.cc cli/correct_command.cc
  cli/info_command.cc cli/synth_command.cc cli/triangulate_command.cc cli/version.cc
  cli/angles_command.cc cli/embed_command.cc cli/report_command.cc cli/run_command.cc
  cli/exchange_command.cc cli/capture_command.cc)
target_link_libraries(df3d_cli PUBLIC df3d_io PRIVATE df3d_calibrate df3d_capture df3d_correct df3d_embed df3d_exchange df3d_pipeline df3d_report df3d_synth df3d_warnings CLI11::CLI11 spdlog::spdlog
  nlohmann_json::nlohmann_json)
if(DF3D_WITH_TORCH)
  target_sources(df3d_cli PRIVATE cli/pose2d_command.cc cli/train_command.cc)
  target_link_libraries(df3d_cli PRIVATE df3d_pose2d)
  target_compile_definitions(df3d_cli PRIVATE DF3D_WITH_TORCH=1)
endif()

target_compile_definitions(df3d_cli PRIVATE DF3D_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
                                          DF3D_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")

add_executable(df3d cli/main.cc)
target_link_libraries(df3d PRIVATE df3d_cli df3d_warnings)
set_target_properties(df3d PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
