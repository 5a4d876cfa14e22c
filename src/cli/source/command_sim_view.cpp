// armada sim view: an episode replayed in a window (the window apps' module)
// where a display exists.

#include <spdlog/spdlog.h>

#include <memory>

#include "armada/common/shutdown.hpp"
#include "command_sim.hpp"
#include "console_module.hpp"

namespace armada::cli {

namespace {

struct ViewArgs {
    std::string episode;
    console::SimViewOptions options;
};

int run_view(const ViewArgs& args) {
    auto record = sim::read_episode(args.episode);
    if (!record) {
        spdlog::error("{}", record.error().message);
        return exit_usage_error;
    }
    auto module = window_module("`armada sim render` draws a contact sheet instead");
    if (!module) {
        spdlog::error("{}", module.error().message);
        return exit_runtime_failure;
    }
    Shutdown::install();
    if (auto shown = module.value()->run_sim_view(*record, args.options, [] { return Shutdown::requested(); });
        !shown) {
        spdlog::error("{}", shown.error().message);
        return exit_runtime_failure;
    }
    return exit_success;
}

}  // namespace

void add_sim_view_command(CLI::App& sim, Run& run) {
    auto args = std::make_shared<ViewArgs>();
    auto* view = sim.add_subcommand("view", "Replay an episode in a window: both cameras, stepped with the keyboard");
    view->add_option("episode", args->episode, "An episode_XXXX.json")->required();
    view->add_option("--size", args->options.size, "Pixels a side of each camera's image")
        ->check(CLI::Range(64, 256))
        ->capture_default_str();
    view->add_option("--rate", args->options.rate_hz, "Steps a second while playing")
        ->check(CLI::Range(0.5, 100.0))
        ->capture_default_str();
    view->add_flag("--paused", args->options.paused, "Start paused at the first step");
    view->callback([&run, args] { run = [args] { return run_view(*args); }; });
}

}  // namespace armada::cli
