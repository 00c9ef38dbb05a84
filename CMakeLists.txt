cmake_minimum_required(VERSION 3.25)
project(df3d VERSION 0.1.0 LANGUAGES CXX)

# --- Build options ----------------------------------------------------------
option(DF3D_WERROR "Treat compiler warnings as errors" ON)
option(DF3D_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DF3D_WITH_TORCH "Build the pose2d module against libtorch" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# --- Dependencies (all from Debian's packages, see tools/install-deps.sh) -----
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc videoio)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(Ceres REQUIRED)
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)
if(DF3D_WITH_TORCH)
  find_package(Torch REQUIRED)
endif()

# Compile flags for df3d's own targets only (third-party headers are SYSTEM).
add_library(df3d_warnings INTERFACE)
target_compile_options(df3d_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                               -Wnon-virtual-dtor -Wno-missing-field-initializers)
if(DF3D_WERROR)
  target_compile_options(df3d_warnings INTERFACE -Werror)
endif()
if(DF3D_SANITIZE)
  # -O1 keeps the sanitized tests fast (the renderer at -O0 is ~20x slower); asserts stay on.
  target_compile_options(df3d_warnings INTERFACE -O1 -fsanitize=address,undefined
                                                 -fno-sanitize-recover=undefined
                                                 -fno-omit-frame-pointer)
  target_link_options(df3d_warnings INTERFACE -fsanitize=address,undefined)
endif()

enable_testing()
set(DF3D_SAMPLE_DIR "${CMAKE_SOURCE_DIR}/../shared/data/deepfly3d-sample"
    CACHE PATH "DeepFly3D's real sample recording, read by tests and benchmarks")

# df3d_test(<module> <name> [LIBS ...]): one gtest executable per test file,
# tests/<module>/<name>_test.cc, registered with ctest through gtest discovery.
include(GoogleTest)
function(df3d_test module name)
  cmake_parse_arguments(ARG "" "" "LIBS;PROPERTIES" ${ARGN})
  set(target ${module}_${name}_test)
  add_executable(${target} ${CMAKE_SOURCE_DIR}/tests/${module}/${name}_test.cc)
  target_link_libraries(${target} PRIVATE df3d_warnings df3d_testing GTest::gtest_main ${ARG_LIBS})
  gtest_discover_tests(${target} TEST_PREFIX "${module}." DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "DF3D_SAMPLE_DIR=${DF3D_SAMPLE_DIR}" ${ARG_PROPERTIES})
endfunction()

add_subdirectory(src)
add_subdirectory(tests)
add_subdirectory(bench)
