#include "armada/config/service_config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <functional>
#include <optional>

#include "armada/common/logging.hpp"
#include "armada/config/yaml_reader.hpp"

namespace armada::config {

namespace {

constexpr int max_domain_id = 232;

Check<std::string> log_level() {
    return [](const std::string& value) -> std::optional<std::string> {
        auto level = logging::parse_level(value);
        if (!level) {
            return level.error().message;
        }
        return std::nullopt;
    };
}

Check<std::string> dds_profile() {
    return [](const std::string& value) -> std::optional<std::string> {
        if (value == "loopback" || value == "loopback-udp" || value == "lan" ||
            value == "discovery-client") {
            return std::nullopt;
        }
        if (value.size() > 4 && value.ends_with(".xml")) {
            return std::nullopt;
        }
        return "must be loopback, loopback-udp, lan, discovery-client or a path to a Fast DDS XML file, got '" +
               value + "'";
    };
}

CommonSettings read_common(MapReader& root) {
    CommonSettings common;
    MapReader dds = root.map("dds");
    common.dds.domain_id = dds.optional("domain_id", 0, in_range(0, max_domain_id));
    common.dds.profile = dds.optional<std::string>("profile", "loopback", dds_profile());
    dds.finish();
    MapReader log = root.map("log");
    const std::string level = log.optional<std::string>("level", "info", log_level());
    if (auto parsed = logging::parse_level(level)) {
        common.log_level = parsed.value();
    }
    log.finish();
    return common;
}

std::array<double, 3> read_vector3(MapReader& parent, std::string_view key,
                                   std::array<double, 3> fallback) {
    MapReader vector = parent.map(key);
    std::array<double, 3> value{};
    constexpr std::array<std::string_view, 3> axes{"x", "y", "z"};
    for (std::size_t i = 0; i < axes.size(); ++i) {
        value[i] = vector.optional(axes[i], fallback[i], in_range(-10.0, 10.0));
    }
    vector.finish();
    return value;
}

// Opens, reads with `read` and reports every issue at once.
template <class Config>
Result<Config> load(const std::string& path, const std::function<Config(MapReader&)>& read) {
    Issues issues;
    auto root = MapReader::open_file(path, issues);
    if (!root) {
        return config_error(issues.to_string());
    }
    Config config = read(*root);
    root->finish();
    if (!issues.empty()) {
        return config_error(issues.to_string());
    }
    if (auto env = apply_environment(config.common.dds); !env) {
        return env.error();
    }
    return config;
}

Check<std::string> detector_name() {
    return [](const std::string& value) -> std::optional<std::string> {
        constexpr std::size_t max_length = 32;  // FloatIndex.detector is a string<32>
        if (value.size() > max_length) {
            return fmt::format("must be at most {} characters long, got {}", max_length,
                               value.size());
        }
        return identifier()(value);
    };
}

DetectorSettings read_detector(MapReader& entry) {
    DetectorSettings d;
    d.name = entry.optional<std::string>("name", d.name, detector_name());
    d.kind = entry.optional<std::string>("kind", d.kind, one_of({"float", "stac", "nearest_neighbour"}));
    d.epsilon = entry.optional("epsilon", d.epsilon, positive());
    d.max_iterations = entry.optional("max_iterations", d.max_iterations, in_range(1, 100000));
    d.tolerance = entry.optional("tolerance", d.tolerance, positive());
    d.fast_tolerance = entry.optional("fast_tolerance", d.fast_tolerance, positive());
    d.budget_ms = entry.optional("budget_ms", d.budget_ms, in_range(0.0, 60000.0));
    d.expert_selection = entry.optional<std::string>("expert_selection", d.expert_selection,
                                                     one_of({"min", "balanced_argmin"}));
    d.precision = entry.optional<std::string>("precision", d.precision,
                                              one_of({"fast", "reference"}));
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
    const bool names_a_detector =
        std::any_of(c.detectors.begin(), c.detectors.end(),
                    [&](const DetectorSettings& d) { return d.name == c.alert_when; });
    if (c.alert_when != "any" && !names_a_detector) {
        root.report("alert_when", fmt::format("must be 'any' or the name of a detector, got '{}'",
                                              c.alert_when));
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
                entry.report("policy_version",
                             fmt::format("duplicate library for task '{}' version '{}'",
                                         library.task, library.policy_version));
            }
        }
        c.libraries.push_back(std::move(library));
    }
    return c;
}

DispatchConfig read_dispatch(MapReader& root) {
    DispatchConfig c;
    c.common = read_common(root);
    c.dispatcher_id = root.optional<std::string>("dispatcher_id", c.dispatcher_id, identifier());
    c.policy = root.optional<std::string>("policy", c.policy,
                                          one_of({"fifo", "margin", "ageing", "fleet_dagger"}));
    c.ageing_per_s = root.optional("ageing_per_s", c.ageing_per_s, in_range(0.0, 1000.0));
    c.ack_timeout_s = root.optional("ack_timeout_s", c.ack_timeout_s, positive());
    c.ownership_strength = root.optional("ownership_strength", c.ownership_strength,
                                         in_range(0, 1000000));
    c.standby_for = root.optional<std::string>("standby_for", "");
    if (!c.standby_for.empty()) {
        if (auto problem = identifier()(c.standby_for)) {
            root.report("standby_for", *problem);
        } else if (c.standby_for == c.dispatcher_id) {
            root.report("standby_for", "a dispatcher cannot stand in for itself");
        }
    }
    c.takeover_after_s = root.optional("takeover_after_s", c.takeover_after_s, in_range(0.5, 600.0));
    c.recovery_window_s = root.optional("recovery_window_s", c.recovery_window_s, in_range(0.0, 60.0));
    c.republish_period_s =
        root.optional("republish_period_s", c.republish_period_s, in_range(0.1, 2.5));
    c.robots = root.string_list("robots", {}, identifier());
    c.tasks = root.string_list("tasks", {}, identifier());
    return c;
}

RobotConfig read_robot(MapReader& root) {
    RobotConfig c;
    c.common = read_common(root);
    c.robot_id = root.required<std::string>("robot_id", identifier());
    c.task = root.required<std::string>("task", identifier());
    c.policy_version = root.optional<std::string>("policy_version", c.policy_version, identifier());
    c.backend = root.optional<std::string>("backend", c.backend, one_of({"sim"}));
    c.embeddings = root.optional<std::string>("embeddings", c.embeddings, one_of({"node", "external"}));
    c.control_rate_hz = root.optional("control_rate_hz", c.control_rate_hz, in_range(0.1, 1000.0));
    // PolicyEmbedding keeps 1000 steps per robot: a restarted FLOAT service recovers the whole episode.
    c.max_steps = root.optional("max_steps", c.max_steps, in_range(1, 1000));
    c.episodes = root.optional("episodes", c.episodes, in_range(0, 100000000));
    c.pause_between_episodes_s =
        root.optional("pause_between_episodes_s", c.pause_between_episodes_s, in_range(0.0, 3600.0));
    c.review_wait_s = root.optional("review_wait_s", c.review_wait_s, in_range(0.0, 3600.0));
    c.data_dir = root.optional<std::string>("data_dir", c.data_dir);
    MapReader start = root.map("start");
    c.start_wait_for_observers = start.optional("wait_for_observers", c.start_wait_for_observers, in_range(0, 64));
    c.start_wait_for_detector = start.optional("wait_for_detector", c.start_wait_for_detector);
    c.start_timeout_s = start.optional("timeout_s", c.start_timeout_s, in_range(0.0, 3600.0));
    start.finish();

    MapReader rewind = root.map("rewind");
    c.rewind_max_speed_mps = rewind.optional("max_speed_mps", c.rewind_max_speed_mps,
                                             in_range(0.001, 2.0));
    c.rewind_max_accel_mps2 = rewind.optional("max_accel_mps2", c.rewind_max_accel_mps2,
                                              in_range(0.01, 100.0));
    rewind.finish();

    MapReader teleop = root.map("teleop");
    c.teleop_max_speed_mps = teleop.optional("max_speed_mps", c.teleop_max_speed_mps,
                                             in_range(0.001, 2.0));
    c.teleop_deadline_ms = teleop.optional("command_deadline_ms", c.teleop_deadline_ms,
                                           in_range(1.0, 10000.0));
    c.teleop_reassign_after_s = teleop.optional("reassign_after_s", c.teleop_reassign_after_s,
                                                in_range(0.5, 3600.0));
    MapReader workspace = teleop.map("workspace");
    c.workspace.min = read_vector3(workspace, "min", c.workspace.min);
    c.workspace.max = read_vector3(workspace, "max", c.workspace.max);
    for (std::size_t i = 0; i < 3; ++i) {
        if (c.workspace.min[i] >= c.workspace.max[i]) {
            workspace.report("max", "every axis of max must be greater than min");
            break;
        }
    }
    workspace.finish();
    teleop.finish();

    MapReader camera = root.map("camera");
    c.camera_width = camera.optional("width", c.camera_width, in_range(16, 4096));
    c.camera_height = camera.optional("height", c.camera_height, in_range(16, 4096));
    c.jpeg_quality = camera.optional("jpeg_quality", c.jpeg_quality, in_range(1, 100));
    camera.finish();

    MapReader sim = root.map("sim");
    c.sim.policy = sim.optional<std::string>("policy", c.sim.policy, one_of({"nearest_neighbour", "torchscript"}));
    c.sim.policy_file = sim.optional<std::string>("policy_file", "");
    if (c.sim.policy == "torchscript" && c.sim.policy_file.empty()) {
        sim.report("policy_file", "required when sim.policy is torchscript (a file from `armada policy train`)");
    }
    c.sim.demos = sim.optional<std::string>("demos", "");
    c.sim.seed = static_cast<std::uint32_t>(sim.optional("seed", 1, in_range(0, 1000000000)));
    c.sim.embedding_dim = sim.optional("embedding_dim", c.sim.embedding_dim, in_range(1, 4096));
    c.sim.encoder = sim.optional<std::string>("encoder", "");
    // 128 chunks of 8 actions of 4 values fill PolicyEmbedding's ACTION_SAMPLES_MAX.
    c.sim.action_samples = sim.optional("action_samples", c.sim.action_samples, in_range(0, 128));
    MapReader failures = sim.map("failures");
    const auto rate = [&](std::string_view key) { return failures.optional(key, 0.0, in_range(0.0, 1.0)); };
    c.sim.slip_rate = rate("slip_rate");
    c.sim.knock_over_rate = rate("knock_over_rate");
    c.sim.stall_rate = rate("stall_rate");
    c.sim.wrong_target_rate = rate("wrong_target_rate");
    c.sim.lighting_change_rate = rate("lighting_change_rate");
    c.sim.distractors = failures.optional("distractors", 0, in_range(0, 3));
    c.sim.force = failures.optional<std::string>(
        "force", c.sim.force,
        one_of({"none", "slip", "knock_over", "stall", "wrong_target", "lighting_change"}));
    failures.finish();
    sim.finish();
    return c;
}

OperatorConfig read_operator(MapReader& root) {
    OperatorConfig c;
    c.common = read_common(root);
    c.operator_id = root.required<std::string>("operator_id", identifier());
    c.tasks = root.string_list("tasks", {}, identifier());
    constexpr std::size_t max_tasks = 8;  // OPERATOR_TASKS_MAX in fleet.idl
    if (c.tasks.size() > max_tasks) {
        root.report("tasks", fmt::format("at most {} tasks, got {}", max_tasks, c.tasks.size()));
    }
    c.device = root.optional<std::string>(
        "device", c.device, one_of({"simulated", "keyboard", "spacemouse", "force_dimension"}));
    c.command_rate_hz = root.optional("command_rate_hz", c.command_rate_hz, in_range(1.0, 1000.0));
    c.scaling = root.optional("scaling", c.scaling, in_range(0.01, 100.0));
    c.simulated_behaviour = root.optional<std::string>("simulated_behaviour", c.simulated_behaviour,
                                                       one_of({"teleop", "hold"}));
    c.hold_time_s = root.optional("hold_time_s", c.hold_time_s, in_range(0.0, 3600.0));
    c.hand_back_after_steps = root.optional("hand_back_after_steps", c.hand_back_after_steps,
                                            in_range(0, 100000));
    c.teleop_timeout_s = root.optional("teleop_timeout_s", c.teleop_timeout_s, in_range(1.0, 86400.0));
    c.judgement_error = root.optional("judgement_error", c.judgement_error, in_range(0.0, 1.0));
    c.judgement_seed = static_cast<std::uint32_t>(root.optional("judgement_seed", 1, in_range(0, 1000000000)));
    c.verdict = root.optional<std::string>(
        "verdict", c.verdict, one_of({"success", "failure", "false_alarm", "discarded"}));
    return c;
}

RecordConfig read_record(MapReader& root) {
    RecordConfig c;
    c.common = read_common(root);
    c.output_dir = root.optional<std::string>("output_dir", c.output_dir, not_empty());
    c.topics = root.string_list("topics", {}, not_empty());
    c.compression = root.optional<std::string>("compression", c.compression, one_of({"zstd", "none"}));
    c.chunk_size_kb = root.optional("chunk_size_kb", c.chunk_size_kb, in_range(1, 1048576));
    MapReader rotate = root.map("rotate");
    c.rotate_size_mb = rotate.optional("size_mb", c.rotate_size_mb, in_range(0, 1048576));
    c.rotate_minutes = rotate.optional("minutes", c.rotate_minutes, in_range(0, 10080));
    rotate.finish();
    return c;
}

template <class Config>
Result<void> discard_value(Result<Config> result) {
    if (!result) {
        return result.error();
    }
    return success();
}

}  // namespace

Result<FloatServiceConfig> load_float_config(const std::string& path) {
    return load<FloatServiceConfig>(path, read_float);
}
Result<DispatchConfig> load_dispatch_config(const std::string& path) {
    return load<DispatchConfig>(path, read_dispatch);
}
Result<RobotConfig> load_robot_config(const std::string& path) {
    return load<RobotConfig>(path, read_robot);
}
Result<OperatorConfig> load_operator_config(const std::string& path) {
    return load<OperatorConfig>(path, read_operator);
}
Result<RecordConfig> load_record_config(const std::string& path) {
    return load<RecordConfig>(path, read_record);
}

const std::vector<std::string>& service_kinds() {
    static const std::vector<std::string> kinds{"float", "dispatch", "robot", "operator", "record"};
    return kinds;
}

Result<void> check_config(const std::string& kind, const std::string& path) {
    if (kind == "float") return discard_value(load_float_config(path));
    if (kind == "dispatch") return discard_value(load_dispatch_config(path));
    if (kind == "robot") return discard_value(load_robot_config(path));
    if (kind == "operator") return discard_value(load_operator_config(path));
    if (kind == "record") return discard_value(load_record_config(path));
    return config_error(fmt::format("unknown service '{}' (expected {})", kind,
                             fmt::join(service_kinds(), ", ")));
}

Result<void> apply_environment(DdsSettings& dds) {
    if (const char* domain = std::getenv("ARMADA_DOMAIN_ID"); domain && *domain) {
        char* end = nullptr;
        const long value = std::strtol(domain, &end, 10);
        if (*end != '\0' || value < 0 || value > max_domain_id) {
            return config_error(fmt::format("environment variable ARMADA_DOMAIN_ID: must be an integer "
                                     "between 0 and {}, got '{}'",
                                     max_domain_id, domain));
        }
        dds.domain_id = static_cast<int>(value);
    }
    if (const char* profile = std::getenv("ARMADA_DDS_PROFILE"); profile && *profile) {
        if (auto problem = dds_profile()(profile)) {
            return config_error("environment variable ARMADA_DDS_PROFILE: " + *problem);
        }
        dds.profile = profile;
    }
    return success();
}

}  // namespace armada::config
