// armada sim: the simulated world without DDS: demonstrations and an expert
// library for FLOAT, offline policy rollouts with ground truth, contact sheets.

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <unistd.h>

#include "armada/float/npy.hpp"
#include "armada/sim/episodes.hpp"
#include "commands.hpp"

namespace armada::cli {

namespace {

namespace fs = std::filesystem;

struct SimArgs {
    std::string task;
    int count = 10;
    std::uint32_t seed = 1;
    std::string output;
    std::string demos;
    int max_steps = 0;
    int dimension = 64;
    double slip_rate = 0.0;
    double knock_over_rate = 0.0;
    double stall_rate = 0.0;
    double wrong_target_rate = 0.0;
    double lighting_change_rate = 0.0;
    int distractors = 0;
    bool json = false;
    std::string episode;
};

void show_progress(const char* what, int done, int total) {
    if (isatty(STDERR_FILENO) != 0) {
        std::cerr << fmt::format("\r{} {}/{}", what, done, total) << (done == total ? "\n" : "") << std::flush;
    }
}

Result<void> write_embeddings(const sim::EpisodeRecord& record, const std::string& path) {
    float_core::EmbeddingMatrix matrix(static_cast<Eigen::Index>(record.embeddings.size()),
                                       static_cast<Eigen::Index>(record.embeddings.front().size()));
    for (std::size_t t = 0; t < record.embeddings.size(); ++t) {
        for (std::size_t k = 0; k < record.embeddings[t].size(); ++k) {
            matrix(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(k)) = record.embeddings[t][k];
        }
    }
    return float_core::write_npy(path, matrix);
}

Result<void> prepare_output(const std::string& dir) {
    std::error_code error;
    fs::create_directories(dir, error);
    if (error) {
        return Error{fmt::format("--output: cannot create {}: {}", dir, error.message())};
    }
    return success();
}

int run_demos(const SimArgs& args) {
    const auto task = sim::parse_task(args.task);
    if (!task) {
        spdlog::error("--task: {}", task.error().message);
        return exit_usage_error;
    }
    for (const auto& dir : {args.output + "/experts", args.output + "/episodes"}) {
        if (auto made = prepare_output(dir); !made) {
            spdlog::error("{}", made.error().message);
            return exit_usage_error;
        }
    }
    const sim::Encoder encoder(args.dimension);
    const int max_steps = args.max_steps > 0 ? args.max_steps : sim::default_max_steps(*task);
    int successes = 0;
    for (int n = 0; n < args.count; ++n) {
        const auto record = sim::run_expert_episode(*task, args.seed + static_cast<std::uint32_t>(n), encoder, max_steps);
        successes += record.success ? 1 : 0;
        const std::string stem = fmt::format("{:04d}", n);
        auto written = sim::write_episode(record, fmt::format("{}/episodes/episode_{}.json", args.output, stem));
        if (written) {
            written = write_embeddings(record, fmt::format("{}/experts/demo_{}.npy", args.output, stem));
        }
        if (!written) {
            spdlog::error("{}", written.error().message);
            return exit_runtime_failure;
        }
        show_progress("demonstrations", n + 1, args.count);
    }
    if (args.json) {
        std::cout << nlohmann::json{{"task", args.task}, {"count", args.count}, {"successes", successes},
                                    {"experts", args.output + "/experts"}}.dump(2)
                  << '\n';
    } else {
        std::cout << fmt::format("{} demonstrations of {} ({} succeeded) in {}/episodes; expert library {}/experts\n",
                                 args.count, args.task, successes, args.output, args.output);
    }
    return exit_success;
}

int run_rollouts(const SimArgs& args) {
    const auto task = sim::parse_task(args.task);
    if (!task) {
        spdlog::error("--task: {}", task.error().message);
        return exit_usage_error;
    }
    auto demos = sim::read_episodes(args.demos + "/episodes");
    if (!demos) {
        spdlog::error("--demos: {}", demos.error().message);
        return exit_usage_error;
    }
    std::vector<sim::Demonstration> demonstrations;
    int longest = 0;
    for (const auto& record : demos.value()) {
        if (record.task != *task) {
            spdlog::error("--demos: {} holds {} demonstrations, not {}", args.demos, sim::task_name(record.task), args.task);
            return exit_usage_error;
        }
        if (record.success) {
            demonstrations.push_back(record.demonstration);
            longest = std::max(longest, record.steps());
        }
    }
    if (auto made = prepare_output(args.output); !made) {
        spdlog::error("{}", made.error().message);
        return exit_usage_error;
    }
    sim::FailureOptions failures;
    failures.slip_rate = args.slip_rate;
    failures.knock_over_rate = args.knock_over_rate;
    failures.stall_rate = args.stall_rate;
    failures.wrong_target_rate = args.wrong_target_rate;
    failures.lighting_change_rate = args.lighting_change_rate;
    failures.distractors = args.distractors;
    const sim::Encoder encoder(args.dimension);
    if (demonstrations.empty()) {
        spdlog::error("--demos: {} has no successful demonstration to imitate", args.demos);
        return exit_usage_error;
    }
    sim::NearestNeighbourPolicy policy(std::move(demonstrations), args.seed);
    // Episodes are capped at L, the longest demonstration: FLOAT's problem size.
    const int max_steps = args.max_steps > 0 ? args.max_steps : longest;
    int successes = 0;
    std::map<std::string, int> modes;
    for (int n = 0; n < args.count; ++n) {
        const auto record = sim::run_policy_episode(*task, args.seed + static_cast<std::uint32_t>(n), policy, failures,
                                                    encoder, max_steps);
        successes += record.success ? 1 : 0;
        if (!record.success) {
            ++modes[record.failure == sim::FailureMode::none ? "policy" : sim::failure_mode_name(record.failure)];
        }
        const std::string stem = fmt::format("{}/episode_{:04d}", args.output, n);
        auto written = sim::write_episode(record, stem + ".json");
        if (written) {
            written = write_embeddings(record, stem + ".npy");
        }
        if (!written) {
            spdlog::error("{}", written.error().message);
            return exit_runtime_failure;
        }
        show_progress("rollouts", n + 1, args.count);
    }
    const double rate = args.count > 0 ? static_cast<double>(successes) / args.count : 0.0;
    if (args.json) {
        std::cout << nlohmann::json{{"task", args.task}, {"count", args.count}, {"success_rate", rate},
                                    {"failures", modes}}.dump(2)
                  << '\n';
    } else {
        std::cout << fmt::format("{} rollouts of {}: success rate {:.2f}", args.count, args.task, rate);
        for (const auto& [mode, count] : modes) {
            std::cout << fmt::format(", {} {}", mode, count);
        }
        std::cout << '\n';
    }
    return exit_success;
}

int run_render(const SimArgs& args) {
    auto record = sim::read_episode(args.episode);
    if (!record) {
        spdlog::error("{}", record.error().message);
        return exit_usage_error;
    }
    const cv::Mat sheet = sim::contact_sheet(record.value());
    if (!cv::imwrite(args.output, sheet)) {
        spdlog::error("--output: cannot write {}", args.output);
        return exit_runtime_failure;
    }
    std::cout << fmt::format("{}: {} steps, {}\n", args.output, record->steps(),
                             record->success ? "success" : fmt::format("failure at step {}", record->failure_step));
    return exit_success;
}

}  // namespace

void add_sim_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand("sim", "The simulated tabletop world: demonstrations, rollouts, renders");
    command->require_subcommand(1);
    auto args = std::make_shared<SimArgs>();
    const auto task_option = [&](CLI::App* sub) {
        sub->add_option("--task", args->task, "pick_place or push")->required()->check(CLI::IsMember(sim::task_names()));
        sub->add_option("--count", args->count, "Episodes")->check(CLI::Range(1, 100000))->capture_default_str();
        sub->add_option("--seed", args->seed, "First episode's seed; episode n uses seed + n")->capture_default_str();
        sub->add_option("--output", args->output, "Output folder")->required();
        sub->add_option("--max-steps", args->max_steps,
                        "Episode cap (default: demos the task's 160 steps; rollouts L, the longest demonstration)")
            ->check(CLI::Range(1, 10000));
        sub->add_option("--embedding-dim", args->dimension, "Encoder output dimension")->check(CLI::Range(1, 4096))->capture_default_str();
        sub->add_flag("--json", args->json, "Print the summary as JSON");
    };

    auto* tasks = command->add_subcommand("tasks", "Print the task names, one a line");
    tasks->callback([&run] {
        run = [] {
            for (const auto& name : sim::task_names()) {
                std::cout << name << '\n';
            }
            return exit_success;
        };
    });

    auto* demos = command->add_subcommand("demos", "Scripted demonstrations: DIR/episodes/*.json and the expert library DIR/experts/*.npy");
    task_option(demos);
    demos->callback([&run, args] { run = [args] { return run_demos(*args); }; });

    auto* rollouts = command->add_subcommand("rollouts", "Policy rollouts without DDS: episode_XXXX.npy (embeddings) and .json (ground truth)");
    task_option(rollouts);
    rollouts->add_option("--demos", args->demos, "Folder written by `armada sim demos`")->required();
    rollouts->add_option("--slip-rate", args->slip_rate, "Probability of a grasp slip per episode")->check(CLI::Range(0.0, 1.0));
    rollouts->add_option("--knock-over-rate", args->knock_over_rate, "... of knocking the object over")->check(CLI::Range(0.0, 1.0));
    rollouts->add_option("--stall-rate", args->stall_rate, "... of the policy stalling")->check(CLI::Range(0.0, 1.0));
    rollouts->add_option("--wrong-target-rate", args->wrong_target_rate, "... of heading for a distractor")->check(CLI::Range(0.0, 1.0));
    rollouts->add_option("--lighting-change-rate", args->lighting_change_rate, "... of a sudden lighting change")->check(CLI::Range(0.0, 1.0));
    rollouts->add_option("--distractors", args->distractors, "Distractor objects on the table")->check(CLI::Range(0, 5));
    rollouts->callback([&run, args] { run = [args] { return run_rollouts(*args); }; });

    auto* render = command->add_subcommand("render", "A contact sheet (side and wrist frames) of an episode");
    render->add_option("episode", args->episode, "An episode_XXXX.json")->required();
    render->add_option("--output", args->output, "PNG file to write")->required();
    render->callback([&run, args] { run = [args] { return run_render(*args); }; });
}

}  // namespace armada::cli
