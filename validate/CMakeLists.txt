# The command-line front end: main.cpp, the subcommands' table
# (commands.cpp) and one file per subcommand in commands/.
add_executable(sbv main.cpp commands.cpp cli_common.cpp
  commands/info.cpp commands/reference.cpp commands/render.cpp commands/validate.cpp commands/merge.cpp
  commands/check.cpp commands/pareto.cpp commands/scaling.cpp commands/camera.cpp commands/methods.cpp
  commands/stress.cpp)
target_include_directories(sbv PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sbv PRIVATE sbv_app sbv_metrics sbv_report sbv_trace sbv_splat sbv_io CLI11::CLI11 TBB::tbb sbv_warnings)
if(TARGET sbv_gl)
  target_link_libraries(sbv PRIVATE sbv_gl)
endif()
install(TARGETS sbv RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
