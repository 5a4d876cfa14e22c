#include "armada/config/robot_config.hpp"

#include "schema.hpp"

namespace armada::config {

namespace {

RobotConfig read_robot(MapReader& root) {
    RobotConfig c;
    c.common = read_common(root);
    c.robot_id = root.required<std::string>("robot_id", identifier());
    c.task = root.required<std::string>("task", identifier());
    c.policy_version = root.optional<std::string>("policy_version", c.policy_version, identifier());
    c.backend = root.choice("backend", c.backend, backends);
    c.embeddings = root.choice("embeddings", c.embeddings, embedding_sources);
    c.control_rate_hz = root.optional("control_rate_hz", c.control_rate_hz, in_range(0.1, 1000.0));
    // PolicyEmbedding keeps 1000 steps per robot: a restarted FLOAT service recovers the whole episode.
    c.max_steps = root.optional("max_steps", c.max_steps, in_range(1, 1000));
    c.episodes = root.optional("episodes", c.episodes, in_range(0, 100000000));
    c.pause_between_episodes_s =
        root.optional("pause_between_episodes_s", c.pause_between_episodes_s, in_range(0.0, 3600.0));
    c.review_wait_s = root.optional("review_wait_s", c.review_wait_s, in_range(0.0, 3600.0));
    c.data_dir = root.optional<std::string>("data_dir", c.data_dir);
    c.state_dir = root.optional<std::string>("state_dir", c.state_dir);
    MapReader start = root.map("start");
    c.start_wait_for_observers = start.optional("wait_for_observers", c.start_wait_for_observers, in_range(0, 64));
    c.start_wait_for_detector = start.optional("wait_for_detector", c.start_wait_for_detector);
    c.start_timeout_s = start.optional("timeout_s", c.start_timeout_s, in_range(0.0, 3600.0));
    start.finish();

    MapReader rewind = root.map("rewind");
    c.rewind_max_speed_mps = rewind.optional("max_speed_mps", c.rewind_max_speed_mps, in_range(0.001, 2.0));
    c.rewind_max_accel_mps2 = rewind.optional("max_accel_mps2", c.rewind_max_accel_mps2, in_range(0.01, 100.0));
    rewind.finish();

    MapReader teleop = root.map("teleop");
    c.teleop_max_speed_mps = teleop.optional("max_speed_mps", c.teleop_max_speed_mps, in_range(0.001, 2.0));
    c.teleop_deadline_ms = teleop.optional("command_deadline_ms", c.teleop_deadline_ms, in_range(1.0, 10000.0));
    c.teleop_reassign_after_s = teleop.optional("reassign_after_s", c.teleop_reassign_after_s, in_range(0.5, 3600.0));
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
    for (const char* moved : {"policy", "policy_file", "action_samples"}) {
        if (sim.has(moved)) {
            sim.report(moved, "moved to policy.kind, policy.file and policy.action_samples");
        }
    }
    c.sim.engine = sim.choice("engine", c.sim.engine, sim::engines);
    if (c.task == "drawer" && c.sim.engine != sim::Engine::mujoco) {
        sim.report("engine", "the drawer task runs on the mujoco engine only (set sim.engine: mujoco)");
    }
    c.sim.demos = sim.optional<std::string>("demos", "");
    c.sim.seed = static_cast<std::uint32_t>(sim.optional("seed", 1, in_range(0, 1000000000)));
    c.sim.embedding_dim = sim.optional("embedding_dim", c.sim.embedding_dim, in_range(1, 4096));
    c.sim.encoder = sim.optional<std::string>("encoder", "");
    MapReader failures = sim.map("failures");
    for (const auto& r : sim::failure_rates) {
        c.sim.failures.*r.rate = failures.optional(r.key, 0.0, in_range(0.0, 1.0));
    }
    c.sim.failures.distractors = failures.optional("distractors", 0, in_range(0, sim::max_distractors));
    c.sim.failures.force = failures.choice("force", c.sim.failures.force, sim::forceable_failure_modes);
    failures.finish();
    sim.finish();

    MapReader policy = root.map("policy");
    c.policy.kind = policy.choice("kind", c.policy.kind, policy_kinds);
    c.policy.file = policy.optional<std::string>("file", "");
    if (c.policy.kind == PolicyKind::torchscript && c.policy.file.empty()) {
        policy.report("file", "required when policy.kind is torchscript (a file from `armada policy train`)");
    }
    if (c.policy.kind == PolicyKind::nearest_neighbour && c.backend != Backend::sim) {
        policy.report("kind",
                      "nearest_neighbour clones the simulation's demonstrations: backend sim only "
                      "(torchscript or external drive any backend)");
    }
    // 128 chunks of 8 actions of 4 values fill PolicyEmbedding's ACTION_SAMPLES_MAX.
    c.policy.action_samples = policy.optional("action_samples", c.policy.action_samples, in_range(0, 128));
    c.policy.deadline_ms = policy.optional("deadline_ms", c.policy.deadline_ms, in_range(1.0, 60000.0));
    policy.finish();
    if (c.policy.kind == PolicyKind::external) {
        c.embeddings = EmbeddingSource::external;  // the policy process publishes them with its actions
    }

    MapReader external = root.map("external");
    c.external.timeout_ms = external.optional("timeout_ms", c.external.timeout_ms, in_range(1.0, 60000.0));
    c.external.camera_timeout_ms =
        external.optional("camera_timeout_ms", c.external.camera_timeout_ms, in_range(1.0, 60000.0));
    external.finish();

    MapReader plugin = root.map("plugin");
    c.plugin.path = plugin.optional<std::string>("path", "");
    c.plugin.config_yaml = plugin.raw_map("config");
    if (c.backend == Backend::plugin && c.plugin.path.empty()) {
        plugin.report("path", "required when backend is plugin (the backend's shared library)");
    }
    plugin.finish();
    return c;
}

}  // namespace

Result<RobotConfig> load_robot_config(const std::string& path) {
    return load<RobotConfig>(path, read_robot);
}

}  // namespace armada::config
