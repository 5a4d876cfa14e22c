# armada analyze: the paper's detection metrics and the fleet's from recordings
# alone, as a terminal table, JSON and a self-contained HTML report (inline SVG).
add_library(armada_analysis STATIC source/metrics.cpp source/report.cpp source/html_report.cpp)
add_library(armada::analysis ALIAS armada_analysis)
target_include_directories(armada_analysis PUBLIC include PRIVATE source)
target_link_libraries(armada_analysis PUBLIC armada::recording nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt)
armada_set_warnings(armada_analysis)
