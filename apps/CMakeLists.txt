add_executable(easyreg
  main.cpp
  cli_common.cpp
  token_options.cpp
  cmd_prepare.cpp
  cmd_simulate.cpp
  cmd_inspect.cpp
  cmd_export.cpp
  bench_common.cpp
  bench_session_suite.cpp
  svg_plot.cpp
  cmd_bench_global.cpp
  cmd_calibrate.cpp
  cmd_bench_icp.cpp
  cmd_bench_icp_speed.cpp
  cmd_bench_tracking.cpp
  cmd_bench_solver.cpp
  cmd_bench_session.cpp
  cmd_bench_stage.cpp
  cmd_eval.cpp
  cmd_serve.cpp
  cmd_replay.cpp
  cmd_import_hl2ss.cpp
  igtl_options.cpp
  view_options.cpp
)
target_link_libraries(easyreg PRIVATE easyreg_core easyreg_io easyreg_sim easyreg_registration easyreg_bench easyreg_calibration easyreg_tracking easyreg_net easyreg_igtl easyreg_view easyreg_sim_headset
  CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX benchmark::benchmark)
target_compile_definitions(easyreg PRIVATE
  EASYREG_VERSION="${PROJECT_VERSION}"
  EASYREG_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_compile_options(easyreg PRIVATE ${EASYREG_WARNINGS})
install(TARGETS easyreg RUNTIME DESTINATION bin)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION share/easyreg)

