// armada float serve: the FLOAT service. armada float feed: publishes a
// recorded rollout's embeddings as a robot would, to try a deployment of the
// service without robots (and in tests).

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>
#include <optional>
#include <thread>

#include "armada/common/clock.hpp"
#include "armada/common/logging.hpp"
#include "armada/common/shutdown.hpp"
#include "armada/common/systemd.hpp"
#include "armada/config/float_config.hpp"
#include "armada/dds/participant.hpp"
#include "armada/float_core/npy.hpp"
#include "armada/float_service/float_service.hpp"
#include "armada/messages/episodes.hpp"
#include "commands.hpp"
#include "progress.hpp"
#include "service_options.hpp"

namespace armada::cli {

namespace {

struct ServeArgs {
    std::string config_file;
    DdsOverrides dds;
    std::optional<std::string> state_file;
    std::optional<std::string> library_root;
    bool json = false;
};

int run_serve(const ServeArgs& args) {
    auto loaded =
        load_service_config<config::FloatServiceConfig>(args.config_file, config::load_float_config, args.dds);
    if (!loaded) {
        spdlog::error("{}", loaded.error().message);
        return exit_usage_error;
    }
    config::FloatServiceConfig config = std::move(loaded).value();
    config.state_file = args.state_file.value_or(config.state_file);
    config.library_root = args.library_root.value_or(config.library_root);
    logging::init({"float", config.service_id, config.common.log_level});

    Shutdown::install();
    auto service = float_service::FloatService::start(config);
    if (!service) {
        spdlog::error("{}", service.error().message);
        return exit_code(service.error());
    }
    systemd::serve_until_shutdown("serving", &service.value()->loops());
    spdlog::info("stopping");
    service.value()->stop();
    const auto s = service.value()->summary();
    if (args.json) {
        nlohmann::json out{{"service_id", config.service_id},
                           {"robots", s.robots},
                           {"evaluations", s.evaluations},
                           {"skipped_evaluations", s.skipped_evaluations},
                           {"alerts", s.alerts},
                           {"input_problems", s.input_problems},
                           {"refused_samples", s.refused_samples},
                           {"refused_verdicts", s.refused_verdicts},
                           {"calibrations", s.calibrations}};
        std::cout << out.dump(2) << '\n';
    } else {
        spdlog::info(
            "{} robot(s), {} evaluations, {} skipped, {} alert(s), {} input problem(s), "
            "{} refused sample(s), {} refused verdict(s), {} calibration(s)",
            s.robots, s.evaluations, s.skipped_evaluations, s.alerts, s.input_problems, s.refused_samples,
            s.refused_verdicts, s.calibrations);
    }
    return exit_success;
}

struct FeedArgs {
    std::string robot_id;
    std::string task;
    std::string policy_version = "v1";
    unsigned episode = 1;
    std::string rollout;
    double rate_hz = 10.0;
    std::string verdict = "none";
    double wait_s = 20.0;
    bool linger = false;
    bool json = false;
    DdsOverrides dds;
};

int run_feed(const FeedArgs& args) {
    auto rollout = float_core::read_npy(args.rollout);
    if (!rollout) {
        spdlog::error("--rollout: {}", rollout.error().message);
        return exit_usage_error;
    }
    auto settings = args.dds.settings();
    if (!settings) {
        spdlog::error("{}", settings.error().message);
        return exit_usage_error;
    }
    const config::DdsSettings& dds = settings.value();
    Shutdown::install();
    auto participant = dds::Participant::create({.domain_id = dds.domain_id,
                                                 .profile = dds.profile,
                                                 .name = "armada float feed " + args.robot_id,
                                                 .writes_in = dds::robot_partition(args.robot_id)});
    if (!participant) {
        spdlog::error("{}", participant.error().message);
        return exit_runtime_failure;
    }
    auto embeddings = participant.value()->create_writer<msg::PolicyEmbedding>();
    auto events = participant.value()->create_writer<msg::EpisodeEvent>();
    if (!embeddings || !events) {
        spdlog::error("{}", (embeddings ? events.error() : embeddings.error()).message);
        return exit_runtime_failure;
    }
    const auto wait = std::chrono::milliseconds(static_cast<long>(args.wait_s * 1000));
    if (!embeddings->wait_for_matched(1, wait)) {
        spdlog::error("no FLOAT service subscribed to {} within {} s", embeddings->topic(), args.wait_s);
        return exit_runtime_failure;
    }
    msg::EpisodeRef ref;
    ref.task(args.task);
    ref.policy_version(args.policy_version);
    ref.episode(args.episode);
    const auto event = [&](msg::EpisodeEventKind kind, msg::Verdict verdict, std::uint32_t step, const char* name) {
        msg::EpisodeEvent e;
        e.robot_id(args.robot_id);
        e.event_id(fmt::format("feed-{}-{}-{}", args.episode, name, now_ns()));
        e.episode(ref);
        e.kind(kind);
        e.verdict(verdict);
        e.step(step);
        e.source_id(args.robot_id);
        e.stamp_ns(now_ns());
        return events->write(e);
    };
    if (auto written = event(msg::EVENT_EPISODE_START, msg::VERDICT_NONE, 0, "start"); !written) {
        spdlog::error("{}", written.error().message);
        return exit_runtime_failure;
    }
    const auto steps = static_cast<int>(rollout->rows());
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(args.rate_hz > 0 ? 1.0 / args.rate_hz : 0.0));
    auto next = std::chrono::steady_clock::now();
    int published = 0;
    {
        Progress progress("published step", steps);
        for (int t = 0; t < steps && !Shutdown::requested(); ++t) {
            msg::PolicyEmbedding sample;
            sample.robot_id(args.robot_id);
            sample.episode(ref);
            sample.step(static_cast<std::uint32_t>(t + 1));
            sample.stamp_ns(now_ns());
            std::vector<float> values(static_cast<std::size_t>(rollout->cols()));
            for (Eigen::Index c = 0; c < rollout->cols(); ++c) {
                values[static_cast<std::size_t>(c)] = static_cast<float>((*rollout)(t, c));
            }
            sample.embedding(std::move(values));
            if (auto written = embeddings->write(sample); !written) {
                spdlog::error("{}", written.error().message);
                return exit_runtime_failure;
            }
            ++published;
            progress.update(published);
            next += period;
            std::this_thread::sleep_until(next);
        }
    }
    const auto last = static_cast<std::uint32_t>(published);
    if (published == steps) {
        (void)event(msg::EVENT_EPISODE_END, msg::VERDICT_NONE, last, "end");
        if (args.verdict != "none") {
            // --verdict is one of the names messages::parse_verdict knows (checked by the option).
            (void)event(msg::EVENT_VERDICT, messages::parse_verdict(args.verdict).value_or(msg::VERDICT_NONE), last,
                        "verdict");
        }
    }
    (void)embeddings->wait_for_acknowledgments(wait);
    (void)events->wait_for_acknowledgments(wait);
    if (args.json) {
        std::cout << nlohmann::json{{"robot_id", args.robot_id}, {"published", published}}.dump() << std::endl;
    } else {
        std::cout << fmt::format("published {} of {} steps as robot '{}'\n", published, steps, args.robot_id)
                  << std::flush;
    }
    if (args.linger) {
        // The durable history lives in this writer: a restarted service recovers from it.
        while (!Shutdown::wait_for(std::chrono::hours(24))) {
        }
    }
    return published == steps ? exit_success : exit_runtime_failure;
}

}  // namespace

void add_float_serve(CLI::App& parent, Run& run) {
    auto* serve =
        parent.add_subcommand("serve", "Run the FLOAT service: embeddings in; indices, alerts and calibration out");
    auto args = std::make_shared<ServeArgs>();
    serve->add_option("--config", args->config_file, "Service configuration (config/float.yaml)")
        ->check(CLI::ExistingFile);
    args->dds.add_to(*serve);
    serve->add_option("--state-file", args->state_file, "Calibration state file (overrides calibration.state_file)");
    serve->add_option("--library-root", args->library_root,
                      "Folder of <task>/<policy_version>/ expert libraries (overrides library_root)");
    serve->add_flag("--json", args->json, "Print the summary at exit as JSON");
    serve->callback([&run, args] { run = [args] { return run_serve(*args); }; });
}

void add_float_feed(CLI::App& parent, Run& run) {
    auto* feed =
        parent.add_subcommand("feed", "Publish a rollout's embeddings (.npy) as a robot would, for trying the service");
    auto args = std::make_shared<FeedArgs>();
    feed->add_option("--robot", args->robot_id, "Robot id")->required();
    feed->add_option("--task", args->task, "Task")->required();
    feed->add_option("--policy-version", args->policy_version, "Policy version")->capture_default_str();
    feed->add_option("--episode", args->episode, "Episode number")->capture_default_str();
    feed->add_option("--rollout", args->rollout, "Embeddings, a .npy (steps x d)")
        ->required()
        ->check(CLI::ExistingFile);
    feed->add_option("--rate", args->rate_hz, "Steps per second; 0: as fast as possible")
        ->check(CLI::Range(0.0, 100000.0))
        ->capture_default_str();
    feed->add_option("--verdict", args->verdict, "Verdict sent after the last step")
        ->check(CLI::IsMember({"none", "success", "failure", "false_alarm", "missed_failure"}))
        ->capture_default_str();
    feed->add_option("--wait", args->wait_s, "Seconds to wait for a FLOAT service")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    feed->add_flag("--linger", args->linger,
                   "Stay until interrupted, keeping the durable history for a restarted service");
    feed->add_flag("--json", args->json, "Print the summary as JSON");
    args->dds.add_to(*feed, environment_defaults);
    feed->callback([&run, args] { run = [args] { return run_feed(*args); }; });
}

}  // namespace armada::cli
