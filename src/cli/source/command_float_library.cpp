// armada float build-library: the expert library of a (task, policy version)
// from recorded or stored episodes.

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <iostream>

#include "armada/exporter/expert_library_builder.hpp"
#include "armada/float_core/expert_library.hpp"
#include "armada/recording/recording.hpp"
#include "commands.hpp"

namespace armada::cli {

namespace {

struct LibraryArgs {
    std::vector<std::string> inputs;
    std::string store;
    std::string task;
    std::string policy_version;
    std::string select = "policy-success";
    std::string output;
    bool overwrite = false;
    bool json = false;
};

int run_build_library(const LibraryArgs& args) {
    if (args.inputs.empty() == args.store.empty()) {
        spdlog::error("give either recordings (MCAP files or folders) or --from-store DIR, not both or neither");
        return exit_usage_error;
    }
    const auto selection = args.select == "human"     ? exporter::DemoSelection::human
                           : args.select == "success" ? exporter::DemoSelection::success
                                                      : exporter::DemoSelection::policy_success;
    exporter::CollectedDemos collected;
    if (!args.store.empty()) {
        auto stored = exporter::demos_from_store(args.store, args.task, args.policy_version, selection);
        if (!stored) {
            spdlog::error("--from-store: {}", stored.error().message);
            return exit_usage_error;
        }
        collected = std::move(stored).value();
    } else {
        auto files = recording::recording_files(args.inputs);
        if (!files) {
            spdlog::error("{}", files.error().message);
            return exit_usage_error;
        }
        auto loaded = recording::load(files.value(), {.observations = false, .progress = {}});
        if (!loaded) {
            spdlog::error("{}", loaded.error().message);
            return exit_runtime_failure;
        }
        for (const auto& warning : loaded->warnings) spdlog::warn("{}", warning);
        collected = exporter::demos_from_recording(loaded.value(), args.task, args.policy_version, selection);
    }
    for (const auto& reason : collected.skipped) spdlog::warn("left out: {}", reason);
    if (collected.demos.empty()) {
        spdlog::error("no {} episode of {} {} to build a library from", args.select, args.task, args.policy_version);
        return exit_runtime_failure;
    }
    if (auto written = exporter::write_expert_library(args.output, collected.demos, args.task, args.policy_version,
                                                      args.overwrite);
        !written) {
        spdlog::error("{}", written.error().message);
        return exit_runtime_failure;
    }
    // Read back the way the FLOAT service will.
    auto library = float_core::ExpertLibrary::load(args.output);
    if (!library) {
        spdlog::error("the written library does not load: {}", library.error().message);
        return exit_runtime_failure;
    }
    if (args.json) {
        std::cout << nlohmann::json{{"output", args.output},
                                    {"task", args.task},
                                    {"policy_version", args.policy_version},
                                    {"selection", args.select},
                                    {"demonstrations", library->size()},
                                    {"dimension", library->dimension()},
                                    {"max_length", library->max_length()},
                                    {"left_out", collected.skipped}}
                         .dump(2)
                  << '\n';
    } else {
        std::cout << fmt::format("{}: {} demonstration(s) of {} {}, d = {}, L = {}\n", args.output, library->size(),
                                 args.task, args.policy_version, library->dimension(), library->max_length());
    }
    return exit_success;
}

}  // namespace

void add_float_build_library(CLI::App& parent, Run& run) {
    auto* command = parent.add_subcommand(
        "build-library", "The expert library of a (task, policy version) from recorded or stored episodes");
    auto args = std::make_shared<LibraryArgs>();
    command->add_option("inputs", args->inputs, "MCAP files written by `armada record`, or folders of them");
    command->add_option("--from-store", args->store,
                        "A robots' episode store (robot.yaml data_dir) instead of recordings");
    command->add_option("--task", args->task, "Task of the library")->required();
    command->add_option("--policy-version", args->policy_version, "Policy version of the library")->required();
    command
        ->add_option("--select", args->select,
                     "Which episodes are demonstrations: policy-success (the policy alone succeeded), success "
                     "(closed with success, with help or not) or human (teleoperated throughout)")
        ->check(CLI::IsMember({"policy-success", "success", "human"}))
        ->capture_default_str();
    command->add_option("--output", args->output, "The library folder (library_root/<task>/<version>/ for the service)")
        ->required();
    command->add_flag("--overwrite", args->overwrite, "Replace an existing folder");
    command->add_flag("--json", args->json, "Print the summary as JSON");
    command->callback([&run, args] { run = [args] { return run_build_library(*args); }; });
}

}  // namespace armada::cli
