#pragma once

// --engine, --policy, --policy-demos, --policy-epochs and --cache: which
// simulated world and policy a command runs, and how the learned one is
// trained on first use.

#include <CLI/CLI.hpp>

#include <string>

#include "armada/sim/engine.hpp"

namespace armada::cli {

struct PolicyOptionTargets {
    sim::Engine& engine;
    std::string& policy;
    int& demonstrations;
    int& epochs;
    std::string& cache_dir;
};

inline void add_policy_options(CLI::App& command, PolicyOptionTargets t, const std::string& learned_means,
                               const std::string& nearest_neighbour_means) {
    command
        .add_option_function<std::string>(
            "--engine",
            [&engine = t.engine](const std::string& name) { engine = parse_choice(sim::engines, name).value(); },
            "The simulated world: mujoco (a 6-joint arm in MuJoCo, rendered offscreen) or planar (the rule-based "
            "world, ~100x cheaper)")
        ->check(CLI::IsMember(choice_names(sim::engines)))
        ->default_str(std::string(name_of(sim::engines, t.engine)));
    command
        .add_option("--policy", t.policy,
                    "learned (" + learned_means + ") or nearest_neighbour (" + nearest_neighbour_means + ")")
        ->check(CLI::IsMember({"learned", "nearest_neighbour"}))
        ->capture_default_str();
    command.add_option("--policy-demos", t.demonstrations, "learned: the scripted demonstrations it is trained on")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    command.add_option("--policy-epochs", t.epochs, "learned: training epochs")
        ->check(CLI::Range(1, 10000))
        ->capture_default_str();
    command.add_option("--cache", t.cache_dir,
                       "learned: where trained policies are kept (default $ARMADA_CACHE_DIR, $XDG_CACHE_HOME/armada or "
                       "~/.cache/armada)");
}

}  // namespace armada::cli
