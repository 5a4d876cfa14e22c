// armada record: the fleet's topics to MCAP until SIGINT/SIGTERM.

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <iostream>
#include <optional>
#include <set>

#include "armada/common/logging.hpp"
#include "armada/common/shutdown.hpp"
#include "armada/common/systemd.hpp"
#include "armada/config/record_config.hpp"
#include "armada/record/foxglove_layout.hpp"
#include "armada/record/recorder.hpp"
#include "armada/recording/recording.hpp"
#include "commands.hpp"
#include "output_folder.hpp"
#include "service_options.hpp"

namespace armada::cli {

namespace {

struct RecordArgs {
    std::string config_file;
    DdsOverrides dds;
    std::optional<std::string> output_dir;
    std::optional<std::vector<std::string>> topics;
    std::optional<int> chunk_size_kb;
    bool no_foxglove = false;
    bool json = false;
};

int run_record(const RecordArgs& args) {
    auto loaded = load_service_config<config::RecordConfig>(args.config_file, config::load_record_config, args.dds);
    if (!loaded) {
        spdlog::error("{}", loaded.error().message);
        return exit_usage_error;
    }
    config::RecordConfig config = std::move(loaded).value();
    config.output_dir = args.output_dir.value_or(config.output_dir);
    config.topics = args.topics.value_or(config.topics);
    config.chunk_size_kb = args.chunk_size_kb.value_or(config.chunk_size_kb);
    if (args.no_foxglove) config.foxglove_views = false;
    logging::init({"record", "record", config.common.log_level});
    Shutdown::install();
    auto recorder = record::Recorder::start(config);
    if (!recorder) {
        spdlog::error("{}", recorder.error().message);
        return exit_code(recorder.error());
    }
    systemd::serve_until_shutdown("recording", &recorder.value()->loops());
    const auto s = recorder.value()->stop();
    std::uint64_t total = 0;
    for (const auto& [topic, count] : s.messages) total += count;
    if (args.json) {
        std::cout << nlohmann::json{{"files", s.files},
                                    {"removed_by_retention", s.removed},
                                    {"messages", s.messages},
                                    {"message_count", total},
                                    {"bytes", s.bytes},
                                    {"dropped_queue_full", s.dropped_queue_full},
                                    {"dropped_write_failed", s.dropped_write_failed},
                                    {"views_skipped", s.views_skipped},
                                    {"last_error", s.last_error}}
                         .dump(2, ' ', false, nlohmann::json::error_handler_t::replace)
                  << '\n';
    } else {
        spdlog::info("{} messages ({} bytes) in {} file(s); dropped {} (queue full), {} (write failed)", total, s.bytes,
                     s.files.size(), s.dropped_queue_full, s.dropped_write_failed);
    }
    return exit_success;
}

struct LayoutArgs {
    std::vector<std::string> from;
    std::vector<std::string> robots;
    std::vector<std::string> operators;
    std::string camera;
    std::string detector = "float";
    std::string output;
};

// The robots that sent embeddings and the operators that sent a status, in name order.
void fleet_of(const recording::Recording& r, std::vector<std::string>& robots, std::vector<std::string>& operators) {
    std::set<std::string> robot_ids, operator_ids;
    for (const auto& e : r.embeddings) robot_ids.insert(e.msg.robot_id().to_string());
    for (const auto& o : r.operators) operator_ids.insert(o.msg.operator_id().to_string());
    robots.assign(robot_ids.begin(), robot_ids.end());
    operators.assign(operator_ids.begin(), operator_ids.end());
}

int run_layout(const LayoutArgs& args) {
    record::LayoutOptions options{args.robots, args.camera, args.operators, args.detector};
    if (!args.from.empty()) {
        auto files = recording::recording_files(args.from);
        auto loaded = files ? recording::load(files.value(), {.observations = false, .progress = {}})
                            : Result<recording::Recording>(files.error());
        if (!loaded) {
            spdlog::error("{}", loaded.error().message);
            return exit_code(loaded.error());
        }
        std::vector<std::string> robots, operators;
        fleet_of(loaded.value(), robots, operators);
        if (options.robots.empty()) options.robots = robots;
        if (options.operators.empty()) options.operators = operators;
        if (options.robots.empty()) {
            spdlog::error("{}: no robot sent an embedding in this recording: name them with --robots",
                          fmt::join(args.from, ", "));
            return exit_usage_error;
        }
    } else if (options.robots.empty()) {
        spdlog::error("name the robots (--robots robot_1 robot_2) or a recording to take them from (--from)");
        return exit_usage_error;
    }
    auto layout = record::foxglove_layout(options);
    if (!layout) {
        spdlog::error("{}", layout.error().message);
        return exit_code(layout.error());
    }
    const std::string text = layout->dump(2) + "\n";
    if (args.output.empty()) {
        std::cout << text;
        return exit_success;
    }
    if (!write_text(args.output, text)) {
        spdlog::error("{}: cannot write the layout", args.output);
        return exit_runtime_failure;
    }
    spdlog::info("wrote {} (Foxglove: Layouts, Import from file)", args.output);
    return exit_success;
}

void add_layout_command(CLI::App& record, Run& run) {
    auto* command = record.add_subcommand(
        "layout",
        "A Foxglove layout for a fleet's recordings: one robot's cameras, λ against Λ per robot, robot modes, the "
        "queue and the operators");
    auto args = std::make_shared<LayoutArgs>();
    command->add_option("--from", args->from,
                        "Recordings (.mcap files or folders) to take the robots and operators from");
    command->add_option("--robots", args->robots,
                        "Robot ids, in the order their plots stack (overrides --from, which takes them in name order)");
    command->add_option("--operators", args->operators, "Operator ids (overrides --from)");
    command->add_option("--camera", args->camera, "The robot whose cameras are shown (default: the first robot)");
    command->add_option("--detector", args->detector, "The detector whose λ and Λ are plotted")->capture_default_str();
    command->add_option("--output", args->output, "Write the layout here (default: standard output)");
    command->callback([&run, args] { run = [args] { return run_layout(*args); }; });
}

}  // namespace

void add_record_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand("record", "Record the fleet's topics to MCAP files until stopped");
    auto args = std::make_shared<RecordArgs>();
    command->add_option("--config", args->config_file, "Recorder configuration (config/record.yaml)")
        ->check(CLI::ExistingFile);
    command->add_option("--output", args->output_dir, "Folder for the .mcap files (overrides output_dir)");
    command->add_option("--topics", args->topics, "Topics to record, e.g. armada/observation (overrides topics)");
    command->add_option("--chunk-size-kb", args->chunk_size_kb, "Uncompressed chunk size (overrides chunk_size_kb)")
        ->check(CLI::Range(1, 65536));
    command->add_flag("--no-foxglove", args->no_foxglove,
                      "Write no Foxglove views (camera frames as foxglove.CompressedImage, poses as "
                      "foxglove.PoseInFrame; overrides foxglove_views)");
    args->dds.add_to(*command);
    command->add_flag("--json", args->json, "Print the summary at exit as JSON");
    add_layout_command(*command, run);
    // Runs after the subcommand's: `armada record layout` leaves its own run in place.
    command->callback([&run, args, command] {
        if (command->get_subcommands().empty()) run = [args] { return run_record(*args); };
    });
}

}  // namespace armada::cli
