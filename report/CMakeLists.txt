# HTML reports: turns results.json into a page; never recomputes a metric.
add_library(sbv_report STATIC html_report.cpp pareto_report.cpp)
target_include_directories(sbv_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sbv_report PUBLIC nlohmann_json::nlohmann_json PRIVATE sbv_util sbv_warnings)
