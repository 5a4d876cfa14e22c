// armada sim supervise / review: the simulated people beside a fleet.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>

#include "armada/common/shutdown.hpp"
#include "armada/operator_app/reviewer.hpp"
#include "armada/operator_app/supervisor.hpp"
#include "command_sim.hpp"
#include "service_options.hpp"

namespace armada::cli {

namespace {

struct SuperviseArgs {
    operator_app::SupervisorOptions options;
    DdsOverrides dds;
    bool json = false;
};

// The DDS settings of a simulated person's process: the environment, then the flags.
bool configure_dds(config::DdsSettings& dds, const DdsOverrides& overrides) {
    auto settings = overrides.settings();
    if (!settings) {
        spdlog::error("{}", settings.error().message);
        return false;
    }
    dds = std::move(settings).value();
    return true;
}

int run_supervise(SuperviseArgs args) {
    if (!configure_dds(args.options.dds, args.dds)) return exit_usage_error;
    Shutdown::install();
    auto supervisor = operator_app::Supervisor::start(args.options);
    if (!supervisor) {
        spdlog::error("{}", supervisor.error().message);
        return exit_runtime_failure;
    }
    spdlog::info("supervisor '{}' on domain {}: watching every simulated robot (reaction {} steps, patience {} steps)",
                 args.options.supervisor_id, args.options.dds.domain_id, args.options.reaction_steps,
                 args.options.patience_steps);
    supervisor.value()->run([] { return Shutdown::requested(); });
    const auto c = supervisor.value()->counters();
    supervisor.value().reset();
    if (args.json) {
        std::cout << nlohmann::json{{"supervisor_id", args.options.supervisor_id},
                                    {"alerts", c.alerts},
                                    {"failures_seen", c.failures_seen},
                                    {"stalls_seen", c.stalls_seen},
                                    {"malformed_scenes", c.malformed_scenes}}
                         .dump()
                  << '\n';
    } else {
        spdlog::info("{} alert(s): {} failures the simulator marked, {} stalls", c.alerts, c.failures_seen,
                     c.stalls_seen);
    }
    return exit_success;
}

struct ReviewArgs {
    operator_app::ReviewerOptions options;
    DdsOverrides dds;
    bool json = false;
};

int run_review(ReviewArgs args) {
    if (!configure_dds(args.options.dds, args.dds)) return exit_usage_error;
    Shutdown::install();
    auto reviewer = operator_app::Reviewer::start(args.options);
    if (!reviewer) {
        spdlog::error("{}", reviewer.error().message);
        return exit_runtime_failure;
    }
    spdlog::info("reviewer '{}' on domain {}: judging every episode that ends without a verdict (judgement error {})",
                 args.options.reviewer_id, args.options.dds.domain_id, args.options.judgement_error);
    reviewer.value()->run([] { return Shutdown::requested(); });
    const auto c = reviewer.value()->counters();
    reviewer.value().reset();
    if (args.json) {
        std::cout << nlohmann::json{{"reviewer_id", args.options.reviewer_id},
                                    {"reviewed", c.reviewed},
                                    {"successes", c.successes},
                                    {"failures", c.failures},
                                    {"missed_failures", c.missed_failures},
                                    {"without_truth", c.without_truth}}
                         .dump()
                  << '\n';
    } else {
        spdlog::info(
            "{} episode(s) reviewed: {} success(es), {} failure(s), {} missed failure(s); {} without ground truth",
            c.reviewed, c.successes, c.failures, c.missed_failures, c.without_truth);
    }
    return exit_success;
}

}  // namespace

void add_sim_people_commands(CLI::App& sim, Run& run) {
    auto* supervise =
        sim.add_subcommand("supervise",
                           "A simulated full-time supervisor (Sirius-style): watches every robot's scene and raises a "
                           "FailureAlert (detector \"human\", no rewind) when one fails or stops making progress");
    auto sup_args = std::make_shared<SuperviseArgs>();
    supervise->add_option("--id", sup_args->options.supervisor_id, "Supervisor id")->capture_default_str();
    supervise
        ->add_option("--reaction-steps", sup_args->options.reaction_steps, "Steps from seeing a failure to the alert")
        ->check(CLI::Range(0, 1000))
        ->capture_default_str();
    supervise
        ->add_option("--patience-steps", sup_args->options.patience_steps,
                     "Steps without progress that count as a failure")
        ->check(CLI::Range(1, 10000))
        ->capture_default_str();
    sup_args->dds.add_to(*supervise, environment_defaults);
    supervise->add_flag("--json", sup_args->json, "Print the counters at exit as JSON");
    supervise->callback([&run, sup_args] { run = [sup_args] { return run_supervise(*sup_args); }; });

    auto* review = sim.add_subcommand(
        "review",
        "A simulated reviewer: judges every episode that ends without a verdict (the step cap) from the "
        "ground truth the robot carries, flagging a failure no alert was raised for as a missed failure");
    auto review_args = std::make_shared<ReviewArgs>();
    review->add_option("--id", review_args->options.reviewer_id, "Reviewer id (the verdicts' source)")
        ->capture_default_str();
    review
        ->add_option("--judgement-error", review_args->options.judgement_error,
                     "Chance of calling a failure a success or the other way round")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
    review->add_option("--seed", review_args->options.seed, "Seed of the misjudgements")->capture_default_str();
    review_args->dds.add_to(*review, environment_defaults);
    review->add_flag("--json", review_args->json, "Print the counters at exit as JSON");
    review->callback([&run, review_args] { run = [review_args] { return run_review(*review_args); }; });
}

}  // namespace armada::cli
