#include "armada/robot/factory.hpp"

#include "armada/robot/external_backend.hpp"
#include "armada/robot/external_policy.hpp"
#include "armada/robot/sim_backend.hpp"
#include "armada/robot/torchscript_policy.hpp"
#include "plugin_backend.hpp"

namespace armada::robot {

namespace {

ArmLimits node_limits(const config::RobotConfig& config) {
    ArmLimits limits;
    limits.workspace_min = Vec3(config.workspace.min[0], config.workspace.min[1], config.workspace.min[2]);
    limits.workspace_max = Vec3(config.workspace.max[0], config.workspace.max[1], config.workspace.max[2]);
    return limits;
}

Result<std::unique_ptr<RobotBackend>> make_backend(const config::RobotConfig& config,
                                                   const std::shared_ptr<dds::Participant>& participant) {
    const double period_s = 1.0 / config.control_rate_hz;
    switch (config.backend) {
        case config::Backend::sim: {
            auto sim = SimBackend::create(config.task, config.sim, config.camera_width, config.camera_height);
            if (!sim) return sim.error();
            return std::unique_ptr<RobotBackend>(std::move(sim).value());
        }
        case config::Backend::external: {
            auto external =
                ExternalBackend::create(participant, config.robot_id, config.external, node_limits(config), period_s);
            if (!external) return external.error();
            return std::unique_ptr<RobotBackend>(std::move(external).value());
        }
        case config::Backend::plugin:
            return load_backend_plugin(config.plugin.path,
                                       {config.robot_id, config.task, config.plugin.config_yaml, period_s});
    }
    return Error{"backend: unknown"};
}

}  // namespace

Result<RobotParts> make_robot_parts(const config::RobotConfig& config,
                                    const std::shared_ptr<dds::Participant>& participant) {
    RobotParts parts;
    auto backend = make_backend(config, participant);
    if (!backend) return backend.error();
    parts.backend = std::move(backend).value();
    parts.sim = dynamic_cast<SimBackend*>(parts.backend.get());

    if (config.policy.kind == config::PolicyKind::external) {
        auto external = ExternalPolicy::create(participant, config.robot_id, config.policy);
        if (!external) return external.error();
        parts.policy = std::move(external).value();
    } else if (parts.sim != nullptr) {
        auto sim = SimPolicy::create(*parts.sim, config.policy, config.sim, config.camera_width, config.camera_height);
        if (!sim) return sim.error();
        parts.policy = std::move(sim).value();
    } else if (config.policy.kind == config::PolicyKind::torchscript) {
        auto learned = TorchscriptPolicy::create(config.policy, config.sim.seed);
        if (!learned) return learned.error();
        parts.policy = std::move(learned).value();
    } else {
        return Error{"policy.kind: nearest_neighbour clones the simulation's demonstrations: backend sim only"};
    }
    return parts;
}

}  // namespace armada::robot
