#include "armada/experiment/detection.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <memory>

#include "armada/common/statistics.hpp"
#include "armada/float/detector.hpp"
#include "armada/float/expert_library.hpp"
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

Result<ScoredEpisode> score(const sim::EpisodeRecord& record, const std::shared_ptr<const fc::ExpertLibrary>& library) {
    ScoredEpisode scored;
    scored.success = record.success;
    scored.steps = record.steps();
    scored.failure_step = record.failure_step;
    scored.outcome = record.success ? "success"
                                    : (record.failure == sim::FailureMode::none ? "policy" : sim::failure_mode_name(record.failure));
    for (const auto kind : kinds) {
        fc::DetectorSpec spec;
        spec.kind = kind;
        auto detector = fc::make_detector(spec, library);
        auto& series = scored.index[fc::detector_kind_name(kind)];
        for (int t = 1; t <= record.steps(); ++t) {
            fc::StepInput input{record.embeddings[static_cast<std::size_t>(t - 1)], std::nullopt};
            const int every = record.sampling.every;
            if ((t - 1) % every == 0 && static_cast<std::size_t>((t - 1) / every) < record.action_samples.size()) {
                input.actions = fc::ActionBatch{record.action_samples[static_cast<std::size_t>((t - 1) / every)],
                                                record.sampling.count, record.sampling.horizon, 4};
            }
            if (auto appended = detector->append(input); !appended) {
                return Error{fmt::format("{} at step {}: {}", fc::detector_kind_name(kind), t, appended.error().message)};
            }
            auto reading = detector->evaluate();
            if (!reading) {
                return Error{fmt::format("{} at step {}: {}", fc::detector_kind_name(kind), t, reading.error().message)};
            }
            series.push_back(reading->index);
        }
    }
    return scored;
}

// The first step whose index exceeds the threshold; -1 when none does.
int alert_step(const std::vector<double>& index, double threshold) {
    for (std::size_t t = 0; t < index.size(); ++t) {
        if (index[t] > threshold) return static_cast<int>(t) + 1;
    }
    return -1;
}

struct Counts {
    int failures = 0, detected = 0, successes = 0, quiet = 0;
    long safe_steps = 0, safe_quiet = 0;
};

Counts count(const std::vector<ScoredEpisode>& episodes, const std::vector<int>& alerts, const std::vector<std::size_t>& which) {
    Counts c;
    for (const std::size_t i : which) {
        const auto& e = episodes[i];
        const int alert = alerts[i];
        const int horizon = e.success ? e.steps : std::max(0, e.failure_step);
        c.safe_steps += horizon;
        c.safe_quiet += alert > 0 ? std::min(horizon, alert - 1) : horizon;
        if (e.success) {
            ++c.successes;
            c.quiet += alert > 0 ? 0 : 1;
        } else {
            ++c.failures;
            c.detected += alert > 0 ? 1 : 0;
        }
    }
    return c;
}

std::optional<double> accuracy_of(const Counts& c) {
    if (c.failures == 0 || c.successes == 0) return std::nullopt;
    return (static_cast<double>(c.detected) / c.failures + static_cast<double>(c.quiet) / c.successes) / 2.0;
}

std::optional<double> weighted_accuracy_of(const Counts& c) {
    if (c.failures == 0 || c.successes == 0) return std::nullopt;
    const double sr = static_cast<double>(c.successes) / (c.successes + c.failures);
    return static_cast<double>(c.detected) / c.failures * sr + static_cast<double>(c.quiet) / c.successes * (1.0 - sr);
}

DetectorResult evaluate(const std::string& name, const std::vector<ScoredEpisode>& test, const std::vector<int>& alerts) {
    DetectorResult r;
    r.name = name;
    std::vector<std::size_t> all(test.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
    const Counts c = count(test, alerts, all);
    r.tpr = wilson(c.detected, c.failures);
    r.tnr = wilson(c.quiet, c.successes);
    r.accuracy = bootstrap(test.size(), [&](const auto& s) { return accuracy_of(count(test, alerts, s)); });
    r.weighted_accuracy = bootstrap(test.size(), [&](const auto& s) { return weighted_accuracy_of(count(test, alerts, s)); });
    r.sample_tnr = bootstrap(test.size(), [&](const auto& s) -> std::optional<double> {
        const Counts k = count(test, alerts, s);
        if (k.safe_steps == 0) return std::nullopt;
        return static_cast<double>(k.safe_quiet) / static_cast<double>(k.safe_steps);
    });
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
        records.push_back(sim::run_policy_episode(task, first_seed + static_cast<std::uint32_t>(n), policy, o.failures,
                                                  encoder, max_steps, {o.action_samples, o.horizon}));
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
        std::vector<sim::Demonstration> demos;
        std::vector<fc::NpyMatrix> experts;
        std::vector<std::string> names;
        int longest = 0;
        for (int n = 0; n < o.demonstrations; ++n) {
            const auto record = sim::run_expert_episode(*task, 1 + static_cast<std::uint32_t>(n), encoder,
                                                        sim::default_max_steps(*task));
            if (!record.success) continue;
            demos.push_back(record.demonstration);
            fc::NpyMatrix m(record.steps(), static_cast<Eigen::Index>(record.embeddings.front().size()));
            for (int t = 0; t < record.steps(); ++t) {
                for (Eigen::Index k = 0; k < m.cols(); ++k) m(t, k) = record.embeddings[static_cast<std::size_t>(t)][static_cast<std::size_t>(k)];
            }
            experts.push_back(std::move(m));
            names.push_back(fmt::format("{}/demo_{:04d}", task_name, n));
            longest = std::max(longest, record.steps());
        }
        if (demos.empty()) return Error{fmt::format("{}: no demonstration succeeded", task_name)};
        auto library = fc::ExpertLibrary::from_matrices(experts, names);
        if (!library) return library.error();
        const auto shared = std::make_shared<const fc::ExpertLibrary>(std::move(library).value());
        sim::NearestNeighbourPolicy policy(demos, 1);

        auto calibration = rollouts(*task, 5000, o.calibration_episodes, policy, o, encoder, longest, task_name + ": calibration");
        auto test = rollouts(*task, 20000, o.test_episodes, policy, o, encoder, longest, task_name + ": test");
        if (!calibration) return calibration.error();
        if (!test) return test.error();
        std::vector<ScoredEpisode> calibrated, tested;
        for (const auto* set : {&calibration.value(), &test.value()}) {
            for (const auto& record : *set) {
                auto scored = score(record, shared);
                if (!scored) return Error{fmt::format("{} seed {}: {}", task_name, record.seed, scored.error().message)};
                (set == &calibration.value() ? calibrated : tested).push_back(std::move(scored).value());
            }
        }

        TaskResult result;
        result.task = task_name;
        result.calibration_episodes = static_cast<int>(calibrated.size());
        result.test_episodes = static_cast<int>(tested.size());
        int successes = 0;
        for (const auto& e : tested) {
            ++result.outcomes[e.outcome];
            successes += e.success ? 1 : 0;
        }
        result.success_rate = wilson(successes, result.test_episodes);
        const std::map<std::string, double> deltas{{"float", o.float_delta}, {"stac", o.stac_delta}, {"nearest_neighbour", o.nn_delta}};
        std::map<std::string, std::vector<int>> alerts;
        std::map<std::string, double> thresholds;
        result.calibration_successes =
            static_cast<int>(std::count_if(calibrated.begin(), calibrated.end(), [](const auto& e) { return e.success; }));
        if (result.calibration_successes == 0) return Error{fmt::format("{}: no calibration rollout succeeded", task_name)};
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
        for (const std::string name : {"float", "stac", "float+stac", "nearest_neighbour"}) {
            DetectorResult r = evaluate(name, tested, alerts[name]);
            const std::string own = name == "float+stac" ? "float" : name;
            r.threshold = thresholds[own];
            r.percentile = 100.0 - deltas.at(own);
            const auto& mine = alerts["float"];
            const auto& theirs = alerts[name];
            r.accuracy_gain_of_float = bootstrap(tested.size(), [&](const auto& s) -> std::optional<double> {
                const auto a = accuracy_of(count(tested, mine, s));
                const auto b = accuracy_of(count(tested, theirs, s));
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
    nlohmann::json out{{"demonstrations", o.demonstrations},
                       {"calibration_episodes", o.calibration_episodes},
                       {"test_episodes", o.test_episodes},
                       {"action_samples", o.action_samples},
                       {"horizon", o.horizon},
                       {"failures",
                        {{"slip_rate", o.failures.slip_rate},
                         {"knock_over_rate", o.failures.knock_over_rate},
                         {"stall_rate", o.failures.stall_rate},
                         {"wrong_target_rate", o.failures.wrong_target_rate},
                         {"lighting_change_rate", o.failures.lighting_change_rate},
                         {"distractors", o.failures.distractors}}},
                       {"tasks", nlohmann::json::array()}};
    for (const auto& t : study.tasks) {
        nlohmann::json task{{"task", t.task},
                            {"calibration_episodes", t.calibration_episodes},
                            {"calibration_successes", t.calibration_successes},
                            {"test_episodes", t.test_episodes},
                            {"success_rate", to_json(t.success_rate)},
                            {"outcomes", t.outcomes},
                            {"seconds", t.seconds},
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
    std::string out = "| task | detector | TPR | TNR | accuracy | weighted accuracy | sample-level TNR | FLOAT's accuracy gain |\n"
                      "|---|---|---|---|---|---|---|---|\n";
    for (const auto& t : study.tasks) {
        for (const auto& d : t.detectors) {
            out += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} |\n", t.task, d.name, cell(d.tpr), cell(d.tnr),
                               cell(d.accuracy), cell(d.weighted_accuracy), cell(d.sample_tnr),
                               d.name == "float" ? std::string("–") : cell(d.accuracy_gain_of_float));
        }
    }
    return out;
}

}  // namespace armada::experiment
