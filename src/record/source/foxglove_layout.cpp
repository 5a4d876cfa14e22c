#include "armada/record/foxglove_layout.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace armada::record {

namespace {

using nlohmann::json;

// Ids go into message-path filters inside single quotes.
bool quotable(const std::string& id) {
    return !id.empty() && std::none_of(id.begin(), id.end(), [](char c) { return c == '\'' || c == '\\'; });
}

std::string filtered(const std::string& topic, const std::string& key, const std::string& id) {
    return fmt::format("{}{{{}=='{}'}}", topic, key, id);
}

json path(const std::string& value, const std::string& label) {
    return {{"value", value}, {"enabled", true}, {"timestampMethod", "receiveTime"}, {"label", label}};
}

json plot(const std::string& title, json paths) {
    return {{"foxglovePanelTitle", title},
            {"paths", std::move(paths)},
            {"showXAxisLabels", true},
            {"showYAxisLabels", true},
            {"showLegend", true},
            {"legendDisplay", "top"},
            {"isSynced", true},
            {"xAxisVal", "timestamp"}};
}

json state_transitions(const std::string& title, json paths) {
    return {{"foxglovePanelTitle", title}, {"paths", std::move(paths)}, {"isSynced", true}};
}

// Panels side by side (row) or stacked (column), each the same share.
json even_split(const char* direction, std::vector<json> parts) {
    if (parts.size() == 1) return parts.front();
    const double share = 100.0 / static_cast<double>(parts.size());
    json first = parts.front();
    parts.erase(parts.begin());
    return {{"direction", direction},
            {"first", std::move(first)},
            {"second", even_split(direction, std::move(parts))},
            {"splitPercentage", share}};
}

}  // namespace

Result<json> foxglove_layout(const LayoutOptions& options) {
    if (options.robots.empty()) return config_error("a Foxglove layout needs at least one robot");
    const std::vector<std::string> detector{options.detector};
    for (const auto* ids : {&options.robots, &options.operators, &detector}) {
        for (const auto& id : *ids) {
            if (!quotable(id)) {
                return config_error(
                    fmt::format("'{}': an id a Foxglove message path cannot hold (empty, or a quote "
                                "or backslash in it)",
                                id));
            }
        }
    }
    const std::string camera = options.camera_robot.empty() ? options.robots.front() : options.camera_robot;
    if (std::find(options.robots.begin(), options.robots.end(), camera) == options.robots.end()) {
        return config_error(fmt::format("camera robot '{}' is not one of the layout's robots", camera));
    }
    json panels = json::object();
    const auto add = [&](const std::string& id, json config) {
        panels[id] = std::move(config);
        return json(id);
    };
    const json cameras = even_split(
        "column", {add("Image!side_cam", {{"foxglovePanelTitle", camera + ": side camera"},
                                          {"imageMode", {{"imageTopic", "armada/" + camera + "/side_cam"}}}}),
                   add("Image!wrist_cam", {{"foxglovePanelTitle", camera + ": wrist camera"},
                                           {"imageMode", {{"imageTopic", "armada/" + camera + "/wrist_cam"}}}})});

    std::vector<json> indices;
    json modes = json::array();
    for (std::size_t i = 0; i < options.robots.size(); ++i) {
        const std::string& robot = options.robots[i];
        const std::string index =
            filtered(filtered("armada/float_index", "robot_id", robot), "detector", options.detector);
        indices.push_back(add(fmt::format("Plot!index{}", i + 1),
                              plot(fmt::format("{}: {} λ against Λ", robot, options.detector),
                                   json::array({path(index + ".index", "λ"), path(index + ".threshold", "Λ")}))));
        modes.push_back(path(filtered("armada/robot_state", "robot_id", robot) + ".mode", robot));
    }
    // The active dispatcher's view (a standby mirrors it).
    const std::string dispatch = "armada/dispatch_status{role==0}";
    std::vector<json> fleet{
        add("StateTransitions!modes", state_transitions("robot modes", modes)),
        add("Plot!queue", plot("intervention queue", json::array({path(dispatch + ".queue_length", "waiting"),
                                                                  path(dispatch + ".offered", "offered"),
                                                                  path(dispatch + ".active", "served now")})))};
    if (!options.operators.empty()) {
        json states = json::array();
        for (const auto& op : options.operators) {
            states.push_back(path(filtered("armada/operator_status", "operator_id", op) + ".state", op));
        }
        fleet.push_back(add("StateTransitions!operators", state_transitions("operator states", states)));
    }
    fleet.push_back(
        add("Plot!operators", plot("operators", json::array({path(dispatch + ".operators_idle", "idle"),
                                                             path(dispatch + ".operators_busy", "busy"),
                                                             path(dispatch + ".operators_offline", "offline")}))));
    json tree = {{"direction", "row"},
                 {"first", cameras},
                 {"second",
                  {{"direction", "row"},
                   {"first", even_split("column", indices)},
                   {"second", even_split("column", fleet)},
                   {"splitPercentage", 50}}},
                 {"splitPercentage", 30}};
    return json{{"configById", std::move(panels)},
                {"globalVariables", json::object()},
                {"userNodes", json::object()},
                {"playbackConfig", {{"speed", 1}}},
                {"layout", std::move(tree)}};
}

}  // namespace armada::record
