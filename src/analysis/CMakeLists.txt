# armada analyze: the paper's detection metrics and the fleet's from recordings
# alone, as a terminal table, JSON and a self-contained HTML report (inline SVG).
armada_add_library(analysis
  SOURCES source/metrics.cpp source/report.cpp source/html_report.cpp
  PUBLIC armada::recording nlohmann_json::nlohmann_json
  PRIVATE armada::messages fmt::fmt)
