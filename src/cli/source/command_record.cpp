// armada record: the fleet's topics to MCAP until SIGINT/SIGTERM.

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <iostream>
#include <optional>

#include "armada/common/logging.hpp"
#include "armada/common/shutdown.hpp"
#include "armada/common/systemd.hpp"
#include "armada/config/record_config.hpp"
#include "armada/record/recorder.hpp"
#include "commands.hpp"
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
                                    {"views_undecodable", s.views_undecodable},
                                    {"last_error", s.last_error}}
                         .dump(2)
                  << '\n';
    } else {
        spdlog::info("{} messages ({} bytes) in {} file(s); dropped {} (queue full), {} (write failed)", total, s.bytes,
                     s.files.size(), s.dropped_queue_full, s.dropped_write_failed);
    }
    return exit_success;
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
    command->callback([&run, args] { run = [args] { return run_record(*args); }; });
}

}  // namespace armada::cli
