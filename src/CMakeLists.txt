set(EASYREG_WARNINGS -Wall -Wextra -Wpedantic -Wno-unknown-pragmas)

# Core: geometry, camera models, model preparation. No I/O, no logging.
add_library(easyreg_core STATIC
  core/camera_fov.cpp
  core/depth_accuracy.cpp
  core/camera_model.cpp
  core/camera_check.cpp
  core/depth_correction.cpp
  core/farthest_point.cpp
  core/median_frame.cpp
  core/frame_cloud.cpp
  core/geometry.cpp
  core/image.cpp
  core/mesh.cpp
  core/plane.cpp
  core/model_prep.cpp
  core/model_box_crop.cpp
  core/rigid_fit.cpp
  core/stats.cpp
  core/raycast.cpp)
target_include_directories(easyreg_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(easyreg_core PUBLIC Eigen3::Eigen)
target_compile_options(easyreg_core PRIVATE ${EASYREG_WARNINGS})

# File formats: meshes, point clouds, camera files, recordings. Our own parsers (PCD included:
# PCL's reader crashed on a fuzzed file), OpenCV only for images and the camera YAML.
add_library(easyreg_io STATIC
  io/camera_io.cpp
  io/crc32.cpp
  io/depth_correction_io.cpp
  io/file_util.cpp
  io/hl2ss_files.cpp
  io/anatomy_io.cpp
  io/image_io.cpp
  io/json_codec.cpp
  io/json_text.cpp
  io/mesh_io.cpp
  io/pcd_io.cpp
  io/ply_io.cpp
  io/recording.cpp
  io/recording_summary.cpp
  io/stl_obj_io.cpp)
target_link_libraries(easyreg_io PUBLIC easyreg_core nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB
  opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_options(easyreg_io PRIVATE ${EASYREG_WARNINGS})

# The AHAT simulator.
add_library(easyreg_sim STATIC
  sim/scenario.cpp
  sim/scenario_json.cpp
  sim/scenario_suite.cpp
  sim/stage_plan.cpp
  sim/sensor_model.cpp
  sim/simulator.cpp)
target_link_libraries(easyreg_sim PUBLIC easyreg_core PRIVATE easyreg_io OpenMP::OpenMP_CXX)
target_compile_options(easyreg_sim PRIVATE ${EASYREG_WARNINGS})

# Eigen -> PCL conversions for the .cpp files that call PCL (registration, baselines): a
# header-only internal target, so PCL types never reach include/easyreg/.
add_library(easyreg_pcl_convert INTERFACE)
target_include_directories(easyreg_pcl_convert INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/pcl_convert)
target_include_directories(easyreg_pcl_convert SYSTEM INTERFACE ${PCL_INCLUDE_DIRS})
target_link_libraries(easyreg_pcl_convert INTERFACE easyreg_core)

# Registration: the TLS solver (own), features and matching (PCL inside the .cpp files).
add_library(easyreg_registration STATIC
  registration/features.cpp
  registration/fpfh.cpp
  registration/global_registration.cpp
  registration/max_clique.cpp
  registration/anderson.cpp
  registration/depth_correction.cpp
  registration/correction_plausibility.cpp
  registration/icp.cpp
  registration/icp_pairs.cpp
  registration/icp_point_to_plane.cpp
  registration/icp_point_to_point.cpp
  registration/icp_quality.cpp
  registration/incidence_correction.cpp
  registration/surface_bias.cpp
  registration/silhouette_support.cpp
  registration/nearest_grid.cpp
  registration/nearest_neighbors.cpp
  registration/sparse_icp.cpp
  registration/robust_estimators.cpp
  registration/tls_solver.cpp)
target_link_libraries(easyreg_registration PUBLIC easyreg_core PRIVATE easyreg_pcl_convert ${PCL_LIBRARIES} OpenMP::OpenMP_CXX)
target_include_directories(easyreg_registration SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(easyreg_registration PRIVATE ${PCL_DEFINITIONS})
target_compile_options(easyreg_registration PRIVATE ${EASYREG_WARNINGS})

# Benchmark code (never in the product path): the registration trials, the ICP pair sets, and
# the PCL and (when installed) Open3D baselines.
add_library(easyreg_bench STATIC bench/baselines.cpp bench/icp_baselines.cpp bench/icp_pairs.cpp
  bench/registration_trial.cpp bench/stage_errors.cpp)
target_link_libraries(easyreg_bench PUBLIC easyreg_core easyreg_registration easyreg_sim PRIVATE easyreg_pcl_convert ${PCL_LIBRARIES})
target_include_directories(easyreg_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(easyreg_bench PRIVATE ${PCL_DEFINITIONS})
if(Open3D_FOUND)
  message(STATUS "Open3D ${Open3D_VERSION} found: benchmark baselines include Open3D")
  target_link_libraries(easyreg_bench PRIVATE Open3D::Open3D)
  target_compile_definitions(easyreg_bench PRIVATE EASYREG_HAVE_OPEN3D)
else()
  message(STATUS "Open3D not found: benchmarks run without the Open3D baselines (apt-get install libopen3d-dev)")
endif()

# Calibration: checkerboard intrinsics and RGB-AHAT extrinsics (OpenCV, Ceres inside the .cpp files only).
add_library(easyreg_calibration STATIC calibration/extrinsics.cpp calibration/intrinsics.cpp)
target_link_libraries(easyreg_calibration PUBLIC easyreg_core PRIVATE opencv_core opencv_imgproc opencv_calib3d Ceres::ceres)
target_include_directories(easyreg_calibration SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_options(easyreg_calibration PRIVATE ${EASYREG_WARNINGS})

# The session pipeline: registration -> tracking state machine (no I/O).
add_library(easyreg_tracking STATIC tracking/pipeline.cpp)
target_link_libraries(easyreg_tracking PUBLIC easyreg_core easyreg_registration)
target_compile_options(easyreg_tracking PRIVATE ${EASYREG_WARNINGS})

# The wire protocol alone (pure bytes; the fuzz target links only this).
add_library(easyreg_protocol STATIC net/protocol.cpp)
target_link_libraries(easyreg_protocol PUBLIC easyreg_core PRIVATE easyreg_io)
target_compile_options(easyreg_protocol PRIVATE ${EASYREG_WARNINGS})

# The session core: frame sources -> the tracking pipeline -> result sinks, and the sources
# and sinks that need no network (recordings, poses JSONL, the session report). No logging.
add_library(easyreg_session STATIC
  session/events_file.cpp
  session/hl2ss_recording_source.cpp
  session/poses_sink.cpp
  session/recording_sink.cpp
  session/recording_source.cpp
  session/report.cpp
  session/session_core.cpp
  session/sink_runner.cpp
  session/status.cpp)
target_link_libraries(easyreg_session PUBLIC easyreg_tracking easyreg_io easyreg_protocol Threads::Threads)
target_compile_options(easyreg_session PRIVATE ${EASYREG_WARNINGS})

# The server (a protocol source and the headset's POSE/STATUS sink), the headset client and
# the session configuration file.
add_library(easyreg_net STATIC
  net/client.cpp
  net/headset_sink.cpp
  net/viewer_sink.cpp
  net/hl2ss_source.cpp
  net/hl2ss_wire.cpp
  net/log_sink.cpp
  net/server.cpp
  net/log_text.cpp
  net/rate_limit.cpp
  net/token.cpp
  net/server_config.cpp
  net/session_config.cpp
  net/socket.cpp)
target_link_libraries(easyreg_net PUBLIC easyreg_protocol easyreg_session Threads::Threads PRIVATE spdlog::spdlog)
target_compile_options(easyreg_net PRIVATE ${EASYREG_WARNINGS})

# OpenIGTLink output (3D Slicer): a session sink; messages packed by libopenigtlink.
add_library(easyreg_igtl STATIC igtl/igtl_messages.cpp igtl/igtl_sink.cpp)
target_link_libraries(easyreg_igtl PUBLIC easyreg_session PRIVATE easyreg_net easyreg_openigtlink_lib)
target_compile_options(easyreg_igtl PRIVATE ${EASYREG_WARNINGS})

# Pictures of the session (snapshots) and the live web view: OpenCV draws and encodes inside
# the .cpp files, cpp-httplib serves (Debian's libcpp-httplib-dev); the page is embedded.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
set(web_sources ${PROJECT_SOURCE_DIR}/web/index.html ${PROJECT_SOURCE_DIR}/web/app.js ${PROJECT_SOURCE_DIR}/web/style.css)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DWEB_DIR=${PROJECT_SOURCE_DIR}/web -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_web.cmake
  DEPENDS ${web_sources} ${PROJECT_SOURCE_DIR}/cmake/embed_web.cmake
  COMMENT "Embedding the web view's page")
add_library(easyreg_view STATIC view/overlay.cpp view/frame_pictures.cpp view/snapshot_sink.cpp view/web_state.cpp
  view/web_view.cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
target_link_libraries(easyreg_view PUBLIC easyreg_session easyreg_net
  PRIVATE easyreg_io opencv_core opencv_imgproc opencv_imgcodecs PkgConfig::CPP_HTTPLIB nlohmann_json::nlohmann_json)
target_include_directories(easyreg_view PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/view)
target_include_directories(easyreg_view SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_options(easyreg_view PRIVATE ${EASYREG_WARNINGS})

# Test and demo harness (never in the server): a simulated HoloLens 2 over a real socket.
add_library(easyreg_sim_headset STATIC sim/simulated_headset.cpp sim/simulator_source.cpp sim/hl2ss_emulator.cpp)
target_link_libraries(easyreg_sim_headset PUBLIC easyreg_sim easyreg_net easyreg_session)
target_compile_options(easyreg_sim_headset PRIVATE ${EASYREG_WARNINGS})

# libFuzzer targets for the message decoder and the file parsers, where clang is the compiler:
#   CC=clang CXX=clang++ cmake -DEASYREG_FUZZ=ON ...; build/src/fuzz_protocol -max_total_time=60
# scripts/fuzz.sh builds and runs every target from its seed corpus.
option(EASYREG_FUZZ "Build the libFuzzer targets for the protocol decoder and the file parsers (clang only)" OFF)
if(EASYREG_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "EASYREG_FUZZ needs clang (libFuzzer)")
  endif()
  # Instrument what the decoder calls too, so the fuzzer sees coverage inside it.
  foreach(lib easyreg_protocol easyreg_io easyreg_core easyreg_sim)
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
  endforeach()
  add_executable(fuzz_protocol net/fuzz_protocol.cpp)
  target_link_libraries(fuzz_protocol PRIVATE easyreg_protocol)
  target_compile_options(fuzz_protocol PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_protocol PRIVATE -fsanitize=fuzzer,address,undefined)
  # The file parsers beside the protocol: hl2ss recorder files and the JSON codec.
  add_executable(fuzz_files io/fuzz_files.cpp)
  target_link_libraries(fuzz_files PRIVATE easyreg_io)
  target_compile_options(fuzz_files PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_files PRIVATE -fsanitize=fuzzer,address,undefined)
  # The scenario JSON with its sensor block (docs/simulator.md).
  add_executable(fuzz_scenario sim/fuzz_scenario.cpp)
  target_link_libraries(fuzz_scenario PRIVATE easyreg_sim)
  target_compile_options(fuzz_scenario PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_scenario PRIVATE -fsanitize=fuzzer,address,undefined)
  # One target per parser family a user or a peer feeds EasyREG (scripts/fuzz.sh runs them all
  # from fuzz/corpus/<target>/): .ereg recordings, the surface formats, the events file, the
  # session config, the camera / depth-correction files and what an hl2ss headset sends.
  foreach(lib easyreg_session easyreg_net)
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
  endforeach()
  foreach(target fuzz_recording fuzz_mesh fuzz_camera_files fuzz_events fuzz_config fuzz_hl2ss)
    add_executable(${target} fuzz/${target}.cpp)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/io)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  endforeach()
  target_link_libraries(fuzz_recording PRIVATE easyreg_io)
  target_link_libraries(fuzz_mesh PRIVATE easyreg_io)
  target_link_libraries(fuzz_camera_files PRIVATE easyreg_io)
  target_link_libraries(fuzz_events PRIVATE easyreg_session)
  target_link_libraries(fuzz_config PRIVATE easyreg_net)
  target_link_libraries(fuzz_hl2ss PRIVATE easyreg_net)  # hl2ss's packets and calibration reply
endif()

# The declared link graph, for scripts/check-link-deps.py (a ctest test): every library must
# link each EasyREG library whose symbols it uses.
set(_easyreg_graph "")
foreach(lib easyreg_core easyreg_io easyreg_sim easyreg_registration easyreg_bench easyreg_calibration easyreg_tracking
            easyreg_protocol easyreg_session easyreg_net easyreg_igtl easyreg_sim_headset easyreg_pcl_convert)
  string(APPEND _easyreg_graph "${lib}: $<TARGET_PROPERTY:${lib},LINK_LIBRARIES> $<TARGET_PROPERTY:${lib},INTERFACE_LINK_LIBRARIES>\n")
endforeach()
file(GENERATE OUTPUT ${PROJECT_BINARY_DIR}/easyreg-link-graph.txt CONTENT "${_easyreg_graph}")
