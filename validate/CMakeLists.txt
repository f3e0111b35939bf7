add_executable(sbv sbv_main.cpp)
target_link_libraries(sbv PRIVATE sbv_shade sbv_io CLI11::CLI11 sbv_warnings)
