// The module's one exported symbol (module.hpp); everything else it links is hidden.

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "armada/console/module.hpp"
#include "armada/console/operator_console.hpp"
#include "sim_view.hpp"

namespace armada::console {

namespace {

Result<void> run_operator_console(const config::OperatorConfig& config, StopFunction stop) {
    auto console = OperatorConsole::start(config);
    if (!console) {
        return console.error();
    }
    spdlog::info("operator console '{}' on domain {}, device {}", config.operator_id, config.common.dds.domain_id,
                 config::name_of(config::devices, config.device));
    console.value()->run([stop] { return stop(); });
    if (const std::string duplicate_of = console.value()->duplicate_of(); !duplicate_of.empty()) {
        return config_error(fmt::format(
            "operator '{}' already runs in '{}', which started first: this console stopped (two consoles with one "
            "id would both accept one offer)",
            config.operator_id, duplicate_of));
    }
    return success();
}

const ModuleEntry entry{module_abi(), run_operator_console, run_sim_view};

}  // namespace

}  // namespace armada::console

extern "C" __attribute__((visibility("default"))) const armada::console::ModuleEntry* armada_console_module() {
    return &armada::console::entry;
}
