// armada analyze: the paper's metrics and the fleet's from recordings alone.

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <iostream>

#include "armada/analysis/report.hpp"
#include "armada/recording/recording.hpp"
#include "commands.hpp"
#include "progress.hpp"

namespace armada::cli {

namespace {

struct AnalyzeArgs {
    std::vector<std::string> inputs;
    std::string html;
    std::string title = "armada deployment report";
    std::size_t max_plots = 60;
    bool json = false;
};

int run_analyze(const AnalyzeArgs& args) {
    auto files = recording::recording_files(args.inputs);
    if (!files) {
        spdlog::error("{}", files.error().message);
        return exit_usage_error;
    }
    Progress progress("reading recordings", static_cast<int>(files->size()));
    auto loaded = recording::load(
        files.value(), {.observations = false,
                        .progress = [&](std::size_t done, std::size_t) { progress.update(static_cast<int>(done)); }});
    if (!loaded) {
        spdlog::error("{}", loaded.error().message);
        return exit_runtime_failure;
    }
    for (const auto& warning : loaded->warnings) {
        spdlog::warn("{}", warning);
    }
    const auto analysis = analysis::analyze(loaded.value());
    if (!args.html.empty()) {
        std::ofstream out(args.html, std::ios::trunc);
        out << analysis::render_html(analysis, {args.title, args.max_plots});
        if (!out.flush()) {
            spdlog::error("--html: cannot write {}", args.html);
            return exit_runtime_failure;
        }
        spdlog::info("report written to {}", args.html);
    }
    if (args.json) {
        std::cout << analysis::to_json(analysis).dump(2) << '\n';
    } else {
        std::cout << analysis::render_table(analysis);
    }
    return exit_success;
}

}  // namespace

void add_analyze_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand(
        "analyze",
        "Failure-detection metrics (TPR, TNR, accuracy, ...) per task and round, and the fleet's, from recordings");
    auto args = std::make_shared<AnalyzeArgs>();
    command->add_option("inputs", args->inputs, "MCAP files written by `armada record`, or folders of them")
        ->required();
    command->add_option("--html", args->html, "Also write an HTML report with plots to this file");
    command->add_option("--title", args->title, "Title of the HTML report")->capture_default_str();
    command->add_option("--max-plots", args->max_plots, "Episodes whose FLOAT curve the report draws")
        ->capture_default_str();
    command->add_flag("--json", args->json, "Print the metrics and every episode as JSON instead of the table");
    command->callback([&run, args] { run = [args] { return run_analyze(*args); }; });
}

}  // namespace armada::cli
