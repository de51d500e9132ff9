find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(easyreg_tests
  test_calibration.cpp
  test_camera.cpp
  test_cli.cpp
  test_fpfh.cpp
  test_frame_cloud.cpp
  test_model_box_crop.cpp
  test_surface_bias.cpp
  test_silhouette_support.cpp
  test_igtl.cpp
  test_global_registration.cpp
  test_hl2ss.cpp
  test_hl2ss_live.cpp
  test_icp.cpp
  test_depth_correction.cpp
  test_mesh_io.cpp
  test_model_prep.cpp
  test_recording.cpp
  test_scenario.cpp
  test_simulator.cpp
  test_sensor_effects.cpp
  test_tls_solver.cpp
  test_tracking.cpp
  test_protocol.cpp
  test_server.cpp
  test_server_attacks.cpp
  test_recording_sink.cpp
  test_correction_plausibility.cpp
  test_session.cpp
  test_viewers.cpp
  test_overlay.cpp
  test_stage.cpp
  test_hostile_inputs.cpp)
target_link_libraries(easyreg_tests PRIVATE easyreg_openigtlink_lib easyreg_core easyreg_io easyreg_sim easyreg_registration easyreg_bench easyreg_calibration easyreg_tracking easyreg_net easyreg_igtl easyreg_sim_headset easyreg_protocol easyreg_view
  opencv_core opencv_calib3d Ceres::ceres
  nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(easyreg_tests PRIVATE
  EASYREG_SHARED_DATA_DIR="${EASYREG_SHARED_DATA_DIR}"
  EASYREG_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  EASYREG_BINARY="$<TARGET_FILE:easyreg>")
add_dependencies(easyreg_tests easyreg igtl_receive_client)

# OpenIGTLink's own example client (Debian: openigtlink-examples), built as a peer the tests
# run against `serve --igtl-port`: we do not write the client that checks our output.
set(EASYREG_IGTL_EXAMPLES /usr/share/doc/openigtlink-examples/examples CACHE PATH "OpenIGTLink's example sources")
add_executable(igtl_receive_client ${EASYREG_IGTL_EXAMPLES}/Receiver/ReceiveClient.cxx)
target_link_libraries(igtl_receive_client PRIVATE easyreg_openigtlink_lib)
target_compile_options(igtl_receive_client PRIVATE -w)  # not our code
target_compile_definitions(easyreg_tests PRIVATE EASYREG_IGTL_RECEIVE_CLIENT="$<TARGET_FILE:igtl_receive_client>")
gtest_discover_tests(easyreg_tests DISCOVERY_TIMEOUT 60)

# The load test (a session's latency while attackers run) measures the server, so it runs
# alone: beside another test the machine's 2 cores, not the server, would set its figures.
add_executable(easyreg_load_tests test_server_load.cpp)
target_link_libraries(easyreg_load_tests PRIVATE easyreg_core easyreg_io easyreg_sim easyreg_tracking easyreg_net
  easyreg_sim_headset easyreg_protocol nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(easyreg_load_tests PRIVATE
  EASYREG_SHARED_DATA_DIR="${EASYREG_SHARED_DATA_DIR}"
  EASYREG_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
gtest_discover_tests(easyreg_load_tests DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE)

# The served-path accuracy suite plays sessions in real time against the 1 s registration
# target, so it runs alone too: beside another test the tibia from 800 mm, which needs a few
# registration attempts, measured its first TRACKING at 1.13 s (0.15 s alone).
add_executable(easyreg_served_tests test_every_anatomy.cpp)
target_link_libraries(easyreg_served_tests PRIVATE easyreg_core easyreg_io easyreg_sim easyreg_tracking easyreg_net
  easyreg_sim_headset easyreg_protocol nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(easyreg_served_tests PRIVATE
  EASYREG_SHARED_DATA_DIR="${EASYREG_SHARED_DATA_DIR}"
  EASYREG_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  EASYREG_BINARY="$<TARGET_FILE:easyreg>")
add_dependencies(easyreg_served_tests easyreg)
gtest_discover_tests(easyreg_served_tests DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE)

# Every library links what it uses (not only what every executable happens to link).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND)
  add_test(NAME Build.EveryLibraryLinksWhatItUses
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check-link-deps.py ${PROJECT_BINARY_DIR})
  # Every JSON parse and dump goes through easyreg/io/json_text.hpp (nesting bound, UTF-8 replace).
  add_test(NAME Build.JsonGoesThroughJsonText
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check-json-sites.py ${PROJECT_SOURCE_DIR})
endif()

# The C# client library (clients/csharp), compiled by Debian's Mono (mono-mcs, mono-runtime)
# and run by the tests against a real server: the headset app's side of the protocol.
find_program(EASYREG_MCS mcs)
find_program(EASYREG_MONO mono)
if(EASYREG_MCS AND EASYREG_MONO)
  set(csharp_out ${PROJECT_BINARY_DIR}/csharp)
  file(GLOB csharp_sources CONFIGURE_DEPENDS
       ${PROJECT_SOURCE_DIR}/clients/csharp/EasyReg.Client/*.cs ${PROJECT_SOURCE_DIR}/clients/csharp/EasyReg.Client.Tests/*.cs)
  add_custom_command(
    OUTPUT ${csharp_out}/EasyReg.Client.dll ${csharp_out}/EasyReg.Client.Tests.exe
    COMMAND bash ${PROJECT_SOURCE_DIR}/clients/csharp/build.sh ${csharp_out}
    DEPENDS ${csharp_sources} ${PROJECT_SOURCE_DIR}/clients/csharp/build.sh
    COMMENT "Compiling the C# client library and its tests with Mono")
  add_custom_target(easyreg_csharp ALL DEPENDS ${csharp_out}/EasyReg.Client.Tests.exe)
  add_executable(easyreg_csharp_tests test_csharp_client.cpp)
  target_link_libraries(easyreg_csharp_tests PRIVATE easyreg_core easyreg_io easyreg_sim easyreg_net easyreg_sim_headset
    easyreg_protocol nlohmann_json::nlohmann_json GTest::gtest_main)
  target_compile_definitions(easyreg_csharp_tests PRIVATE
    EASYREG_SHARED_DATA_DIR="${EASYREG_SHARED_DATA_DIR}"
    EASYREG_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    EASYREG_BINARY="$<TARGET_FILE:easyreg>"
    EASYREG_MONO="${EASYREG_MONO}"
    EASYREG_CSHARP_TESTS_EXE="${csharp_out}/EasyReg.Client.Tests.exe")
  add_dependencies(easyreg_csharp_tests easyreg easyreg_csharp)
  # Serial: the client streams in real time and its display-pose bounds are a user's, not a
  # loaded machine's (in a clean-clone CI the display test erred 1.06 / 2.98 mm median / p95
  # beside another test, 0.21 / 0.43 mm alone).
  gtest_discover_tests(easyreg_csharp_tests DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE)
else()
  message(WARNING "Mono (mcs, mono) not found: the C# client library's tests are not built (scripts/install-deps.sh installs it)")
endif()

# The live web view in a real browser: Debian's chromium, chromium-driver and python3-selenium
# (scripts/install-deps.sh) drive the page against `serve --ui-port` during a simulated session.
# Serial: its 2-second windows are about what a user sees, not what a loaded CI machine can do.
if(EXISTS /usr/bin/chromium AND EXISTS /usr/bin/chromedriver)
  add_test(NAME WebView.InARealBrowser
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/browser/test_web_view.py
                   --easyreg $<TARGET_FILE:easyreg> --model ${PROJECT_SOURCE_DIR}/data/spine_lumbar_L1-L5_vhm.ply
                   --scenario ${PROJECT_SOURCE_DIR}/data/scenarios/moving.json --artifacts ${PROJECT_BINARY_DIR}/test-artifacts/web-view)
  set_tests_properties(WebView.InARealBrowser PROPERTIES TIMEOUT 240 RUN_SERIAL TRUE)
else()
  message(WARNING "chromium/chromedriver not found: the web view's browser test is not registered (scripts/install-deps.sh installs them)")
endif()
