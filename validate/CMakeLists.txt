# The command-line front end: main.cpp, the subcommands' table
# (commands.cpp) and one file per subcommand in commands/ (every file
# there is built: a new subcommand is its file and its row).
file(GLOB sbv_command_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.cpp)
add_executable(sbv main.cpp commands.cpp cli_common.cpp ${sbv_command_files})
target_include_directories(sbv PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sbv PRIVATE sbv_app sbv_metrics sbv_report sbv_trace sbv_splat sbv_io CLI11::CLI11 TBB::tbb sbv_warnings)
if(TARGET sbv_gl)
  target_link_libraries(sbv PRIVATE sbv_gl)
endif()
install(TARGETS sbv RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
