#include "armada/config/operator_config.hpp"

#include <fmt/format.h>

#include "schema.hpp"

namespace armada::config {

namespace {

OperatorConfig read_operator(MapReader& root) {
    OperatorConfig c;
    c.common = read_common(root);
    c.operator_id = root.required<std::string>("operator_id", identifier());
    c.tasks = root.string_list("tasks", {}, identifier());
    constexpr std::size_t max_tasks = 8;  // OPERATOR_TASKS_MAX in fleet.idl
    if (c.tasks.size() > max_tasks) {
        root.report("tasks", fmt::format("at most {} tasks, got {}", max_tasks, c.tasks.size()));
    }
    c.device = root.choice("device", c.device, devices);
    c.command_rate_hz = root.optional("command_rate_hz", c.command_rate_hz, in_range(1.0, 1000.0));
    c.scaling = root.optional("scaling", c.scaling, in_range(0.01, 100.0));
    c.simulated_behaviour = root.choice("simulated_behaviour", c.simulated_behaviour, simulated_behaviours);
    c.hold_time_s = root.optional("hold_time_s", c.hold_time_s, in_range(0.0, 3600.0));
    c.hand_back_after_steps = root.optional("hand_back_after_steps", c.hand_back_after_steps, in_range(0, 100000));
    c.teleop_timeout_s = root.optional("teleop_timeout_s", c.teleop_timeout_s, in_range(1.0, 86400.0));
    c.judgement_error = root.optional("judgement_error", c.judgement_error, in_range(0.0, 1.0));
    c.judgement_seed = static_cast<std::uint32_t>(root.optional("judgement_seed", 1, in_range(0, 1000000000)));
    c.verdict = root.choice("verdict", c.verdict, release_verdicts);
    return c;
}

}  // namespace

Result<OperatorConfig> load_operator_config(const std::string& path) {
    return load<OperatorConfig>(path, read_operator);
}

}  // namespace armada::config
