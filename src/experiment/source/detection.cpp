#include "armada/experiment/detection.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <memory>

#include "armada/common/detection_counts.hpp"
#include "armada/common/statistics.hpp"
#include "armada/float_core/alert_tracker.hpp"
#include "armada/float_core/detector.hpp"
#include "armada/float_core/expert_library.hpp"
#include "armada/policy/policy_cache.hpp"
#include "armada/policy/sim_policy.hpp"
#include "armada/sim/episodes.hpp"

namespace armada::experiment {

namespace fc = armada::float_core;

namespace {

// Every detector's index after each step of one rollout.
struct ScoredEpisode {
    bool success = false;
    int steps = 0;
    int failure_step = -1;
    std::string outcome;
    std::map<std::string, std::vector<double>> index;  // by detector kind name
};

const std::vector<fc::DetectorKind> kinds{fc::DetectorKind::float_ot, fc::DetectorKind::stac,
                                          fc::DetectorKind::nearest_neighbour};

using Library = std::shared_ptr<const fc::ExpertLibrary>;

// One detector's index after each step over `embeddings`, fed the record's
// sampled chunks when `with_actions` (they belong to the record's own embeddings).
Result<std::vector<double>> index_series(fc::DetectorKind kind, const Library& library,
                                         const std::vector<std::vector<float>>& embeddings,
                                         const sim::EpisodeRecord& record, bool with_actions) {
    fc::DetectorSpec spec;
    spec.kind = kind;
    auto detector = fc::make_detector(spec, library);
    std::vector<double> series;
    const int every = record.sampling.every;
    for (std::size_t t = 0; t < embeddings.size(); ++t) {
        fc::StepInput input{embeddings[t], std::nullopt};
        const std::size_t batch = t / static_cast<std::size_t>(every);
        if (with_actions && t % static_cast<std::size_t>(every) == 0 && batch < record.action_samples.size()) {
            input.actions =
                fc::ActionBatch{record.action_samples[batch], record.sampling.count, record.sampling.horizon, 4};
        }
        if (auto appended = detector->append(input); !appended) {
            return Error{
                fmt::format("{} at step {}: {}", fc::detector_kind_name(kind), t + 1, appended.error().message)};
        }
        auto reading = detector->evaluate();
        if (!reading) {
            return Error{
                fmt::format("{} at step {}: {}", fc::detector_kind_name(kind), t + 1, reading.error().message)};
        }
        series.push_back(reading->index);
    }
    return series;
}

// `library` holds the same embeddings as the record's; `random_library` the
// random-feature encoder's, for records that keep those too.
Result<ScoredEpisode> score(const sim::EpisodeRecord& record, const Library& library, const Library& random_library) {
    ScoredEpisode scored;
    scored.success = record.success;
    scored.steps = record.steps();
    scored.failure_step = record.failure_step;
    scored.outcome = sim::outcome_name(record);
    for (const auto kind : kinds) {
        auto series = index_series(kind, library, record.embeddings, record, true);
        if (!series) return series.error();
        scored.index[fc::detector_kind_name(kind)] = std::move(series).value();
    }
    // The clock: how long the episode has run (its threshold: a calibration success's length).
    auto& clock = scored.index["clock"];
    for (int t = 1; t <= record.steps(); ++t) clock.push_back(t);
    if (random_library && !record.encoder_embeddings.empty()) {
        auto series =
            index_series(fc::DetectorKind::float_ot, random_library, record.encoder_embeddings, record, false);
        if (!series) return Error{fmt::format("float on random embeddings: {}", series.error().message)};
        scored.index["float_random_embedding"] = std::move(series).value();
    }
    return scored;
}

// The step at which the service would alert on this series (AlertTracker's
// rule: the first index above the threshold); -1 when none does.
int alert_step(const std::vector<double>& index, double threshold) {
    fc::AlertTracker tracker(0.5);  // the rewind target is not scored here
    tracker.set_threshold(threshold);
    for (std::size_t t = 0; t < index.size(); ++t) {
        if (auto alert = tracker.observe(static_cast<int>(t) + 1, index[t])) return alert->step;
    }
    return -1;
}

struct Counts {
    DetectionCounts episodes;
    SafeSteps steps;
};

Counts count(const std::vector<ScoredEpisode>& episodes, const std::vector<int>& alerts,
             const std::vector<std::size_t>& which) {
    Counts c;
    for (const std::size_t i : which) {
        const auto& e = episodes[i];
        c.episodes.add(!e.success, alerts[i] > 0);
        c.steps.add(e.success, e.steps, e.failure_step, alerts[i]);
    }
    return c;
}

DetectorResult evaluate(const std::string& name, const std::vector<ScoredEpisode>& test, const std::vector<int>& alerts,
                        int window) {
    DetectorResult r;
    r.name = name;
    std::vector<double> delays;
    int failures = 0, early = 0;
    for (std::size_t i = 0; i < test.size(); ++i) {
        if (test[i].success) continue;
        ++failures;
        if (alerts[i] <= 0) continue;
        const int delay = alerts[i] - std::max(0, test[i].failure_step);
        delays.push_back(delay);
        early += delay <= window ? 1 : 0;
    }
    r.tpr_within_window = wilson(early, failures);
    if (!delays.empty()) {
        r.delay_median = percentile(delays, 50.0);
        r.delay_q25 = percentile(delays, 25.0);
        r.delay_q75 = percentile(delays, 75.0);
    }
    std::vector<std::size_t> all(test.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
    const Counts c = count(test, alerts, all);
    r.tpr = c.episodes.tpr_interval();
    r.tnr = c.episodes.tnr_interval();
    r.accuracy = bootstrap(test.size(), [&](const auto& s) { return count(test, alerts, s).episodes.accuracy(); });
    r.weighted_accuracy =
        bootstrap(test.size(), [&](const auto& s) { return count(test, alerts, s).episodes.weighted_accuracy(); });
    r.sample_tnr = bootstrap(test.size(), [&](const auto& s) { return count(test, alerts, s).steps.tnr(); });
    for (std::size_t i = 0; i < test.size(); ++i) {
        auto& [alerted, total] = r.alerted_by_outcome[test[i].outcome];
        alerted += alerts[i] > 0 ? 1 : 0;
        ++total;
    }
    return r;
}

Result<std::vector<sim::EpisodeRecord>> rollouts(sim::Task task, std::uint32_t first_seed, int count,
                                                 sim::ImitationPolicy& policy, const DetectionOptions& o,
                                                 const sim::Encoder& encoder, int max_steps, const std::string& stage) {
    std::vector<sim::EpisodeRecord> records;
    for (int n = 0; n < count; ++n) {
        policy.reseed(first_seed + static_cast<std::uint32_t>(n));
        records.push_back(sim::run_policy_episode(task, first_seed + static_cast<std::uint32_t>(n), policy, o.failures,
                                                  encoder, max_steps, {o.action_samples, o.horizon}, o.engine));
        if (o.progress) o.progress(stage, n + 1, count);
    }
    return records;
}

}  // namespace

Result<DetectionStudy> run_detection(const DetectionOptions& o) {
    if (o.action_samples < 2) return Error{"action samples: STAC needs at least 2 chunks per batch"};
    if (o.horizon <= sim::NearestNeighbourPolicy::chunk_steps) {
        return Error{fmt::format("horizon: chunks of {} actions do not overlap when {} are executed", o.horizon,
                                 sim::NearestNeighbourPolicy::chunk_steps)};
    }
    DetectionStudy study;
    study.options = o;
    const sim::Encoder encoder(64);
    for (const auto& task_name : o.tasks) {
        const auto began = std::chrono::steady_clock::now();
        auto task = sim::parse_task(task_name);
        if (!task) return Error{fmt::format("tasks: {}", task.error().message)};
        // Demonstrations: the policy's training data and FLOAT's expert library.
        std::vector<sim::EpisodeRecord> records, training;
        int longest = 0;
        const int generated =
            o.policy == "learned" ? std::max(o.demonstrations, o.policy_demonstrations) : o.demonstrations;
        for (int n = 0; n < generated; ++n) {
            auto record = sim::run_expert_episode(*task, o.seed + 1 + static_cast<std::uint32_t>(n), encoder,
                                                  sim::default_max_steps(*task), o.engine);
            if (!record.success) continue;
            if (n < o.demonstrations) {
                longest = std::max(longest, record.steps());
                records.push_back(record);
            }
            if (n < o.policy_demonstrations) training.push_back(std::move(record));
        }
        if (records.empty()) return Error{fmt::format("{}: no demonstration succeeded", task_name)};
        const auto library_of = [&](const std::vector<std::vector<std::vector<float>>>& series) -> Result<Library> {
            std::vector<fc::NpyMatrix> experts;
            std::vector<std::string> names;
            for (std::size_t d = 0; d < series.size(); ++d) {
                fc::NpyMatrix m(static_cast<Eigen::Index>(series[d].size()),
                                static_cast<Eigen::Index>(series[d].front().size()));
                for (Eigen::Index t = 0; t < m.rows(); ++t) {
                    for (Eigen::Index k = 0; k < m.cols(); ++k) {
                        m(t, k) = series[d][static_cast<std::size_t>(t)][static_cast<std::size_t>(k)];
                    }
                }
                experts.push_back(std::move(m));
                names.push_back(fmt::format("{}/demo_{:04d}", task_name, records[d].seed));
            }
            auto library = fc::ExpertLibrary::from_matrices(experts, names);
            if (!library) return library.error();
            return Library(std::make_shared<const fc::ExpertLibrary>(std::move(library).value()));
        };
        std::vector<std::vector<std::vector<float>>> random_series;
        for (const auto& r : records) random_series.push_back(r.embeddings);
        auto random_library = library_of(random_series);
        if (!random_library) return random_library.error();

        std::unique_ptr<sim::ImitationPolicy> policy;
        Library shared = *random_library;
        std::string policy_file;
        if (o.policy == "learned") {
            policy::PolicyRequest request;
            request.task = task_name;
            request.demonstrations = training;
            request.training.epochs = o.policy_epochs;
            request.cache_dir = o.cache_dir;
            if (o.progress) o.progress(task_name + ": policy (trained once, then cached)", 0, 1);
            auto cached = policy::cached_policy(request);
            if (!cached) return Error{fmt::format("{}: the learned policy: {}", task_name, cached.error().message)};
            policy_file = cached->path;
            // FLOAT's library: the demonstrations re-embedded by the policy's own encoder.
            std::vector<std::vector<std::vector<float>>> latent_series;
            for (const auto& r : records) {
                auto latent = policy::embed_steps(cached->policy, r);
                if (!latent)
                    return Error{
                        fmt::format("{}: the library in the policy's latent: {}", task_name, latent.error().message)};
                latent_series.push_back(std::move(latent).value());
            }
            auto latent_library = library_of(latent_series);
            if (!latent_library) return latent_library.error();
            shared = *latent_library;
            policy::set_threads(1);
            policy = std::make_unique<policy::LearnedSimPolicy>(std::move(cached->policy), 1);
        } else {
            std::vector<sim::Demonstration> demos;
            for (const auto& r : records) demos.push_back(r.demonstration);
            policy = std::make_unique<sim::NearestNeighbourPolicy>(std::move(demos), 1);
        }
        const Library baseline = o.policy == "learned" ? *random_library : nullptr;

        auto calibration = rollouts(*task, o.seed + 5000, o.calibration_episodes, *policy, o, encoder, longest,
                                    task_name + ": calibration");
        auto test =
            rollouts(*task, o.seed + 20000, o.test_episodes, *policy, o, encoder, longest, task_name + ": test");
        if (!calibration) return calibration.error();
        if (!test) return test.error();
        std::vector<ScoredEpisode> calibrated, tested;
        for (const auto* set : {&calibration.value(), &test.value()}) {
            for (const auto& record : *set) {
                auto scored = score(record, shared, baseline);
                if (!scored)
                    return Error{fmt::format("{} seed {}: {}", task_name, record.seed, scored.error().message)};
                (set == &calibration.value() ? calibrated : tested).push_back(std::move(scored).value());
            }
        }

        TaskResult result;
        result.task = task_name;
        result.policy_file = policy_file;
        result.calibration_episodes = static_cast<int>(calibrated.size());
        result.test_episodes = static_cast<int>(tested.size());
        int successes = 0;
        for (const auto& e : tested) {
            ++result.outcomes[e.outcome];
            successes += e.success ? 1 : 0;
        }
        result.success_rate = wilson(successes, result.test_episodes);
        std::map<std::string, double> deltas{{"float", o.float_delta},
                                             {"stac", o.stac_delta},
                                             {"nearest_neighbour", o.nn_delta},
                                             {"clock", o.clock_delta}};
        if (baseline) deltas["float_random_embedding"] = o.float_delta;
        std::map<std::string, std::vector<int>> alerts;
        std::map<std::string, double> thresholds;
        result.calibration_successes = static_cast<int>(
            std::count_if(calibrated.begin(), calibrated.end(), [](const auto& e) { return e.success; }));
        if (result.calibration_successes == 0)
            return Error{fmt::format("{}: no calibration rollout succeeded", task_name)};
        for (const auto& [name, delta] : deltas) {
            std::vector<double> finals;
            for (const auto& e : calibrated) {
                if (e.success) finals.push_back(e.index.at(name).back());
            }
            thresholds[name] = percentile(finals, 100.0 - delta);
            for (const auto& e : tested) alerts[name].push_back(alert_step(e.index.at(name), thresholds[name]));
        }
        // FLOAT + action: an alert when either raises one, at the earlier step.
        std::vector<int> either;
        for (std::size_t i = 0; i < tested.size(); ++i) {
            const int a = alerts["float"][i], b = alerts["stac"][i];
            either.push_back(a < 0 ? b : (b < 0 ? a : std::min(a, b)));
        }
        alerts["float+stac"] = either;
        std::vector<std::string> reported{"float", "stac", "float+stac", "nearest_neighbour", "clock"};
        if (baseline) reported.push_back("float_random_embedding");
        for (const std::string& name : reported) {
            DetectorResult r = evaluate(name, tested, alerts[name], o.onset_window);
            const std::string own = name == "float+stac" ? "float" : name;
            r.threshold = thresholds[own];
            r.percentile = 100.0 - deltas.at(own);
            const auto& mine = alerts["float"];
            const auto& theirs = alerts[name];
            r.accuracy_gain_of_float = bootstrap(tested.size(), [&](const auto& s) -> std::optional<double> {
                const auto a = count(tested, mine, s).episodes.accuracy();
                const auto b = count(tested, theirs, s).episodes.accuracy();
                if (!a || !b) return std::nullopt;
                return *a - *b;
            });
            result.detectors.push_back(std::move(r));
        }
        result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
        study.tasks.push_back(std::move(result));
    }
    return study;
}

namespace {

std::string cell(const Estimate& e) {
    if (!e.value) return "–";
    return fmt::format("{:.3f} [{:.3f}, {:.3f}]", *e.value, e.low, e.high);
}

}  // namespace

nlohmann::json to_json(const DetectionStudy& study) {
    const auto& o = study.options;
    nlohmann::json out{{"engine", sim::engine_name(o.engine)},
                       {"policy", o.policy},
                       {"policy_demonstrations",
                        o.policy == "learned" ? nlohmann::json(o.policy_demonstrations) : nlohmann::json(nullptr)},
                       {"seed", o.seed},
                       {"onset_window", o.onset_window},
                       {"demonstrations", o.demonstrations},
                       {"calibration_episodes", o.calibration_episodes},
                       {"test_episodes", o.test_episodes},
                       {"action_samples", o.action_samples},
                       {"horizon", o.horizon},
                       {"failures", sim::failure_json(o.failures)},
                       {"tasks", nlohmann::json::array()}};
    for (const auto& t : study.tasks) {
        nlohmann::json task{
            {"task", t.task},
            {"calibration_episodes", t.calibration_episodes},
            {"calibration_successes", t.calibration_successes},
            {"test_episodes", t.test_episodes},
            {"success_rate", to_json(t.success_rate)},
            {"outcomes", t.outcomes},
            {"seconds", t.seconds},
            {"policy_file", t.policy_file.empty() ? nlohmann::json(nullptr) : nlohmann::json(t.policy_file)},
            {"detectors", nlohmann::json::array()}};
        for (const auto& d : t.detectors) {
            task["detectors"].push_back({{"detector", d.name},
                                         {"threshold", d.threshold},
                                         {"percentile", d.percentile},
                                         {"tpr", to_json(d.tpr)},
                                         {"tnr", to_json(d.tnr)},
                                         {"accuracy", to_json(d.accuracy)},
                                         {"weighted_accuracy", to_json(d.weighted_accuracy)},
                                         {"sample_tnr", to_json(d.sample_tnr)},
                                         {"float_accuracy_gain", to_json(d.accuracy_gain_of_float)},
                                         {"tpr_within_window", to_json(d.tpr_within_window)},
                                         {"delay_steps", d.delay_median ? nlohmann::json{{"median", *d.delay_median},
                                                                                         {"q25", *d.delay_q25},
                                                                                         {"q75", *d.delay_q75}}
                                                                        : nlohmann::json(nullptr)},
                                         {"alerted_by_outcome", [&] {
                                              nlohmann::json by = nlohmann::json::object();
                                              for (const auto& [outcome, n] : d.alerted_by_outcome) {
                                                  by[outcome] = {{"alerted", n.first}, {"episodes", n.second}};
                                              }
                                              return by;
                                          }()}});
        }
        out["tasks"].push_back(std::move(task));
    }
    return out;
}

std::string markdown_table(const DetectionStudy& study) {
    std::string out = fmt::format(
        "| task | detector | TPR | TNR | accuracy | weighted accuracy | sample-level TNR | FLOAT's accuracy gain | "
        "TPR within {} steps of onset | delay (median [q25, q75]) |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n",
        study.options.onset_window);
    for (const auto& t : study.tasks) {
        for (const auto& d : t.detectors) {
            const std::string delay =
                d.delay_median ? fmt::format("{:.0f} [{:.0f}, {:.0f}]", *d.delay_median, *d.delay_q25, *d.delay_q75)
                               : std::string("–");
            out += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", t.task, d.name, cell(d.tpr),
                               cell(d.tnr), cell(d.accuracy), cell(d.weighted_accuracy), cell(d.sample_tnr),
                               d.name == "float" ? std::string("–") : cell(d.accuracy_gain_of_float),
                               cell(d.tpr_within_window), delay);
        }
    }
    return out;
}

}  // namespace armada::experiment
