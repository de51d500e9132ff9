cmake_minimum_required(VERSION 3.25)
# C is declared because VTK (pulled in by PCL's config) needs MPI::MPI_C on Debian.
project(easyreg VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(EASYREG_BUILD_TESTS "Build the GoogleTest suites" ON)
set(EASYREG_SHARED_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data"
    CACHE PATH "Real test meshes and the AHAT unit-ray table (tests and benchmarks read them here)")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(MPI COMPONENTS C)          # before PCL: VTK's targets reference MPI::MPI_C
find_package(PCL 1.13 REQUIRED COMPONENTS common io kdtree search features)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(Ceres 2.1 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)
find_package(benchmark REQUIRED)
# OpenIGTLink 1.11 (protocol v2, what 3D Slicer's OpenIGTLinkIF reads): Debian's package ships
# a config with variables only, so the library gets a target here.
find_package(OpenIGTLink REQUIRED)
find_library(EASYREG_OPENIGTLINK_LIBRARY NAMES OpenIGTLink HINTS ${OpenIGTLink_LIBRARY_DIRS} REQUIRED)
add_library(easyreg_openigtlink_lib INTERFACE)
target_include_directories(easyreg_openigtlink_lib SYSTEM INTERFACE ${OpenIGTLink_INCLUDE_DIRS})
target_link_libraries(easyreg_openigtlink_lib INTERFACE ${EASYREG_OPENIGTLINK_LIBRARY} Threads::Threads)
# Benchmark baseline only, never the product path (Debian: libopen3d-dev).
find_package(Open3D QUIET)

# Every target can name the version (WELCOME, --version, recordings).
add_compile_definitions(EASYREG_VERSION_STRING="${PROJECT_VERSION}")

add_subdirectory(src)
add_subdirectory(apps)
if(EASYREG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
