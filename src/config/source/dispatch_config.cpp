#include "armada/config/dispatch_config.hpp"

#include "schema.hpp"

namespace armada::config {

namespace {

DispatchConfig read_dispatch(MapReader& root) {
    DispatchConfig c;
    c.common = read_common(root);
    c.dispatcher_id = root.optional<std::string>("dispatcher_id", c.dispatcher_id, identifier());
    c.policy = root.choice("policy", c.policy, dispatch_policies);
    c.ageing_per_s = root.optional("ageing_per_s", c.ageing_per_s, in_range(0.0, 1000.0));
    c.ack_timeout_s = root.optional("ack_timeout_s", c.ack_timeout_s, positive());
    c.ownership_strength = root.optional("ownership_strength", c.ownership_strength, in_range(0, 1000000));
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
    c.republish_period_s = root.optional("republish_period_s", c.republish_period_s, in_range(0.1, 2.5));
    c.robots = root.string_list("robots", {}, identifier());
    c.tasks = root.string_list("tasks", {}, identifier());
    return c;
}

}  // namespace

Result<DispatchConfig> load_dispatch_config(const std::string& path) {
    return load<DispatchConfig>(path, read_dispatch);
}

}  // namespace armada::config
