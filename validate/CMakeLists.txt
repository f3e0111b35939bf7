add_executable(sbv sbv_main.cpp)
target_link_libraries(sbv PRIVATE sbv_metrics sbv_report sbv_trace sbv_splat sbv_io CLI11::CLI11 TBB::tbb sbv_warnings)
install(TARGETS sbv RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
