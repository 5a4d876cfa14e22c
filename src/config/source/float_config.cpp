#include "armada/config/float_config.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "schema.hpp"

namespace armada::config {

namespace {

Check<std::string> detector_name() {
    return [](const std::string& value) -> std::optional<std::string> {
        constexpr std::size_t max_length = 32;  // FloatIndex.detector is a string<32>
        if (value.size() > max_length) {
            return fmt::format("must be at most {} characters long, got {}", max_length, value.size());
        }
        return identifier()(value);
    };
}

DetectorSettings read_detector(MapReader& entry) {
    DetectorSettings d;
    d.name = entry.optional<std::string>("name", d.name, detector_name());
    d.kind = entry.choice("kind", d.kind, detector_kinds);
    d.epsilon = entry.optional("epsilon", d.epsilon, positive());
    d.max_iterations = entry.optional("max_iterations", d.max_iterations, in_range(1, 100000));
    d.tolerance = entry.optional("tolerance", d.tolerance, positive());
    d.fast_tolerance = entry.optional("fast_tolerance", d.fast_tolerance, positive());
    d.budget_ms = entry.optional("budget_ms", d.budget_ms, in_range(0.0, 60000.0));
    d.expert_selection = entry.choice("expert_selection", d.expert_selection, expert_selections);
    d.precision = entry.choice("precision", d.precision, precisions);
    d.stride = entry.optional("stride", d.stride, in_range(1, 1000));
    d.rewind_ratio = entry.optional("rewind_ratio", d.rewind_ratio, in_range(0.0, 1.0));
    entry.finish();
    return d;
}

FloatServiceConfig read_float(MapReader& root) {
    FloatServiceConfig c;
    c.common = read_common(root);
    c.service_id = root.optional<std::string>("service_id", c.service_id, identifier());
    c.workers = root.optional("workers", c.workers, in_range(1, 64));

    if (root.has("detectors")) {
        c.detectors.clear();
        for (MapReader& entry : root.map_list("detectors")) {
            DetectorSettings detector = read_detector(entry);
            for (const auto& earlier : c.detectors) {
                if (earlier.name == detector.name) {
                    entry.report("name", fmt::format("duplicate detector name '{}'", detector.name));
                }
            }
            c.detectors.push_back(std::move(detector));
        }
        if (c.detectors.empty()) {
            root.report("detectors", "needs at least one detector");
        }
    }
    c.alert_when = root.optional<std::string>("alert_when", c.alert_when, not_empty());
    const bool names_a_detector = std::any_of(c.detectors.begin(), c.detectors.end(),
                                              [&](const DetectorSettings& d) { return d.name == c.alert_when; });
    if (c.alert_when != "any" && !names_a_detector) {
        root.report("alert_when", fmt::format("must be 'any' or the name of a detector, got '{}'", c.alert_when));
    }

    MapReader calibration = root.map("calibration");
    c.delta_initial = calibration.optional("delta_initial", c.delta_initial, in_range(0.0, 100.0));
    c.delta_step = calibration.optional("delta_step", c.delta_step, in_range(0.0, 100.0));
    c.state_file = calibration.optional<std::string>("state_file", c.state_file, not_empty());
    c.calibration_frozen = calibration.optional("frozen", c.calibration_frozen);
    c.false_alarm_margin = calibration.optional("false_alarm_margin", c.false_alarm_margin, in_range(0.0, 10.0));
    calibration.finish();

    c.replay_age_ms = root.optional("replay_age_ms", c.replay_age_ms, in_range(1.0, 3600000.0));
    c.robots = root.string_list("robots", {}, identifier());
    c.reviewers = root.string_list("reviewers", c.reviewers, identifier());
    c.max_robots = root.optional("max_robots", c.max_robots, in_range(1, 1024));
    c.library_root = root.optional<std::string>("library_root", "");
    for (MapReader& entry : root.map_list("libraries")) {
        ExpertLibrarySettings library;
        library.task = entry.required<std::string>("task", identifier());
        library.policy_version = entry.required<std::string>("policy_version", identifier());
        library.path = entry.required<std::string>("path", not_empty());
        library.inherit_from = entry.optional<std::string>("inherit_from", "");
        entry.finish();
        for (const auto& earlier : c.libraries) {
            if (earlier.task == library.task && earlier.policy_version == library.policy_version) {
                entry.report("policy_version", fmt::format("duplicate library for task '{}' version '{}'", library.task,
                                                           library.policy_version));
            }
        }
        c.libraries.push_back(std::move(library));
    }
    return c;
}

}  // namespace

Result<FloatServiceConfig> load_float_config(const std::string& path) {
    return load<FloatServiceConfig>(path, read_float);
}

}  // namespace armada::config
