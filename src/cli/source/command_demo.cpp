// armada demo: the simulated fleet on this machine, watched live, summarised from its recording.

#include <spdlog/spdlog.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <iostream>

#include "armada/common/shutdown.hpp"
#include "armada/demo/demo.hpp"
#include "commands.hpp"
#include "output_folder.hpp"
#include "policy_options.hpp"

namespace armada::cli {

namespace {

int run_demo(demo::DemoOptions options, bool json) {
    if (options.output.empty()) options.output = timestamped_folder("armada-demo");
    options.live_view = !json && isatty(STDERR_FILENO) != 0;
    Shutdown::install();
    auto summary = demo::run(
        options, [] { return Shutdown::requested(); }, std::cerr);
    if (!summary) {
        spdlog::error("{}", summary.error().message);
        return exit_runtime_failure;
    }
    const auto& s = summary.value();
    if (json) {
        std::cout << s.dump(2) << '\n';
        return exit_success;
    }
    const auto rate = [](const nlohmann::json& j, const std::string& key) {
        if (j[key].is_null()) return std::string("-");
        const auto& ci = j[key + "_interval"];
        return ci.is_object() ? fmt::format("{:.2f} [{:.2f}, {:.2f}]", j[key].get<double>(), ci["low"].get<double>(),
                                            ci["high"].get<double>())
                              : fmt::format("{:.3f}", j[key].get<double>());
    };
    const auto detection = [&](const nlohmann::json& j) {
        return fmt::format(
            "{} episodes ({} failed, {} fine): TPR {}, TNR {}, accuracy {}, weighted accuracy {}, "
            "policy alone {}",
            j["episodes"].get<int>(), j["failures"].get<int>(), j["successes"].get<int>(), rate(j, "tpr"),
            rate(j, "tnr"), rate(j, "accuracy"), rate(j, "weighted_accuracy"), rate(j, "policy_success_rate"));
    };
    const bool truth = s["labels"] == "ground_truth";
    std::cout << fmt::format(
        "success rate {}, intervention rate {}, operator occupancy {}\n"
        "detection against {}: {}\n"
        "detection against the operators' labels: {}\n"
        "recording: {}\nreport:    {}\ndataset:   {}\nsummary:   {}/summary.json\nfoxglove:  {} (a layout for the "
        "recording; docs/record.md)\n",
        rate(s, "success_rate"), rate(s, "intervention_rate"), rate(s, "operator_occupancy"),
        truth ? "the ground truth (the simulation's)" : "the operators' labels (no ground truth recorded)",
        detection(s), detection(s["operator_labels"]),
        s["recordings"].empty() ? "" : s["recordings"][0].get<std::string>(), s["report"].get<std::string>(),
        s["dataset"].get<std::string>(), options.output, s.value("foxglove_layout", std::string()));
    return exit_success;
}

}  // namespace

void add_demo_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand(
        "demo",
        "A simulated fleet on this machine (robots, FLOAT, dispatcher, operator, recorder), watched live, then "
        "summarised, reported and exported from its recording");
    auto options = std::make_shared<demo::DemoOptions>();
    auto json = std::make_shared<bool>(false);
    command->add_option("--robots", options->robots, "Simulated robots")
        ->check(CLI::Range(1, 32))
        ->capture_default_str();
    command->add_option("--operators", options->operators, "Operators")
        ->check(CLI::Range(1, 16))
        ->capture_default_str();
    command->add_option("--tasks", options->tasks, "Tasks the robots take in turn")
        ->check(CLI::IsMember({"pick_place", "push"}))
        ->capture_default_str();
    command->add_option("--episodes", options->episodes_per_robot, "Episodes per robot")
        ->check(CLI::Range(1, 10000))
        ->capture_default_str();
    command
        ->add_option("--duration", options->duration_s, "Stop after this many seconds (0: when the episodes are done)")
        ->check(CLI::Range(0.0, 86400.0))
        ->capture_default_str();
    command->add_option("--output", options->output,
                        "Folder for the recording, report, dataset, logs (default: armada-demo-<time>)");
    command->add_option("--domain", options->domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
    command->add_option("--profile", options->profile, "DDS profile")->capture_default_str();
    command->add_option("--rate", options->rate_hz, "Control rate of the robots (Hz)")
        ->check(CLI::Range(1.0, 100.0))
        ->capture_default_str();
    command
        ->add_option("--judgement-error", options->judgement_error,
                     "Chance that a simulated operator or the reviewer misjudges an episode")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
    add_policy_options(
        *command,
        {options->engine, options->policy, options->policy_demonstrations, options->policy_epochs, options->cache_dir},
        "the visuomotor policy; trained on first use, about 10 minutes per task on 2 cores, then cached",
        "cloning over object positions");
    command->add_flag("--gui-operator", options->gui_operator,
                      "The first operator opens the console window (needs a display)");
    command->add_flag("--json", *json, "Print the summary as JSON (no live view)");
    command->callback([&run, options, json] { run = [options, json] { return run_demo(*options, *json); }; });
}

}  // namespace armada::cli
