// armada export: recorded or stored episodes to training data.

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <iostream>

#include "armada/exporter/writers.hpp"
#include "armada/recording/recording.hpp"
#include "commands.hpp"
#include "progress.hpp"

namespace armada::cli {

namespace {

struct ExportArgs {
    std::vector<std::string> inputs;
    std::string store;
    std::string format = "zarr";
    std::string output;
    std::string compression = "blosc";
    exporter::Selection selection;
    bool sample_weights = false;
    bool overwrite = false;
    bool json = false;
};

int run_export(const ExportArgs& args) {
    if (args.inputs.empty() == args.store.empty()) {
        spdlog::error("give either recordings (MCAP files or folders) or --from-store DIR, not both or neither");
        return exit_usage_error;
    }
    exporter::Collected collected;
    if (!args.store.empty()) {
        auto stored = exporter::from_store(args.store, args.selection);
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
        Progress reading("reading recordings", static_cast<int>(files->size()));
        auto loaded =
            recording::load(files.value(), {.observations = true, .progress = [&](std::size_t done, std::size_t) {
                                                reading.update(static_cast<int>(done));
                                            }});
        if (!loaded) {
            spdlog::error("{}", loaded.error().message);
            return exit_runtime_failure;
        }
        for (const auto& warning : loaded->warnings) spdlog::warn("{}", warning);
        collected = exporter::from_recording(loaded.value(), args.selection);
    }
    for (const auto& reason : collected.skipped) spdlog::warn("left out: {}", reason);
    if (collected.episodes.empty()) {
        spdlog::error("no episode to export ({} left out)", collected.skipped.size());
        return exit_runtime_failure;
    }
    exporter::ExportOptions options;
    options.compression = args.compression == "none" ? exporter::Compression::none : exporter::Compression::blosc_zstd;
    options.sample_weights = args.sample_weights;
    options.overwrite = args.overwrite;
    Progress progress("exporting episodes", static_cast<int>(collected.episodes.size()));
    options.progress = [&progress](std::size_t done, std::size_t) { progress.update(static_cast<int>(done)); };
    auto written = args.format == "zarr" ? exporter::write_replay_buffer(args.output, collected.episodes, options)
                                         : exporter::write_robomimic(args.output, collected.episodes, options);
    if (!written) {
        spdlog::error("{}", written.error().message);
        return exit_runtime_failure;
    }
    const auto& s = written.value();
    if (args.json) {
        std::cout << nlohmann::json{{"output", args.output},
                                    {"format", args.format},
                                    {"episodes", s.episodes},
                                    {"rows", s.rows},
                                    {"rows_per_mode", s.rows_per_mode},
                                    {"image_height", s.image_height},
                                    {"image_width", s.image_width},
                                    {"left_out", collected.skipped}}
                         .dump(2)
                  << '\n';
    } else {
        std::cout << fmt::format("{}: {} episode(s), {} row(s) ({}x{} images); {} left out\n", args.output, s.episodes,
                                 s.rows, s.image_width, s.image_height, collected.skipped.size());
        for (const auto& [mode, rows] : s.rows_per_mode) std::cout << fmt::format("  {:<17} {}\n", mode, rows);
    }
    return exit_success;
}

}  // namespace

void add_export_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand(
        "export",
        "Episodes from recordings or episode stores to a zarr ReplayBuffer or robomimic HDF5 (Sirius labels)");
    auto args = std::make_shared<ExportArgs>();
    command->add_option("inputs", args->inputs, "MCAP files written by `armada record`, or folders of them");
    command->add_option("--from-store", args->store,
                        "A robots' episode store (robot.yaml data_dir) instead of recordings");
    command->add_option("--format", args->format, "zarr (Diffusion Policy ReplayBuffer) or robomimic (HDF5)")
        ->check(CLI::IsMember({"zarr", "robomimic"}))
        ->capture_default_str();
    command->add_option("--output", args->output, "The .zarr folder or .hdf5 file to write")->required();
    command->add_option("--task", args->selection.tasks, "Only these tasks (repeatable)");
    command->add_option("--policy-version", args->selection.policy_versions, "Only these policy versions (repeatable)");
    command->add_flag("--successful-only", args->selection.successful_only,
                      "Only episodes closed with a success verdict (with or without an intervention)");
    command
        ->add_option("--pre-intervention-steps", args->selection.pre_intervention_steps,
                     "Robot rows before an intervention labelled PRE_INTV (intv_labels -10)")
        ->check(CLI::Range(0, 10000))
        ->capture_default_str();
    command->add_flag(
        "--sample-weights", args->sample_weights,
        "Add Sirius-style sample weights (pre-intervention 0, interventions weighed like the robot rows)");
    command->add_option("--compression", args->compression, "blosc (zstd; gzip in HDF5) or none")
        ->check(CLI::IsMember({"blosc", "none"}))
        ->capture_default_str();
    command->add_flag("--overwrite", args->overwrite, "Replace an existing output");
    command->add_flag("--json", args->json, "Print the summary as JSON");
    command->callback([&run, args] { run = [args] { return run_export(*args); }; });
}

}  // namespace armada::cli
