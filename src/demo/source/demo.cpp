#include "armada/demo/demo.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

#include "armada/analysis/report.hpp"
#include "armada/common/clock.hpp"
#include "armada/common/process.hpp"
#include "armada/dds/participant.hpp"
#include "armada/exporter/writers.hpp"
#include "armada/float_core/expert_library.hpp"
#include "armada/policy/policy_cache.hpp"
#include "armada/record/foxglove_layout.hpp"
#include "armada/recording/recording.hpp"
#include "armada/sim/episodes.hpp"
#include "armada/sim/world.hpp"

namespace armada::demo {

namespace fs = std::filesystem;
namespace msg = armada::msg;

namespace {

struct Child {
    std::string name;
    pid_t pid = -1;
    bool running() const { return pid > 0; }
};

// Reaps a child that has exited; true when it has.
bool exited(Child& child) {
    int status = 0;
    if (child.pid > 0 && ::waitpid(child.pid, &status, WNOHANG) == child.pid) {
        child.pid = -1;
        return true;
    }
    return child.pid <= 0;
}

void stop_and_wait(std::vector<Child>& children) {
    for (auto& c : children) {
        if (c.running()) ::kill(c.pid, SIGINT);
    }
    for (auto& c : children) {
        if (!c.running()) continue;
        int status = 0;
        ::waitpid(c.pid, &status, 0);
        c.pid = -1;
    }
}

const char* mode_name(msg::RobotMode mode) {
    switch (mode) {
        case msg::MODE_IDLE: return "idle";
        case msg::MODE_POLICY: return "policy";
        case msg::MODE_REWINDING: return "rewinding";
        case msg::MODE_WAITING_FOR_OPERATOR: return "waiting";
        case msg::MODE_SCENE_RESET: return "scene reset";
        case msg::MODE_TELEOP: return "teleop";
        case msg::MODE_HOLDING: return "holding";
        case msg::MODE_EPISODE_DONE: return "done";
        case msg::MODE_FAULT: return "fault";
    }
    return "?";
}

// What the live view shows, fed by DDS callbacks.
class FleetWatch {
public:
    Result<void> start(int domain, const std::string& profile) {
        auto participant = dds::Participant::create({domain, profile, "armada demo view", nullptr});
        if (!participant) return participant.error();
        participant_ = participant.value();
        dds::ReaderOptions<msg::RobotState> states;
        states.on_sample = [this](const msg::RobotState& s, const auto& info) {
            if (!info.valid_data) return;
            std::lock_guard lock(mutex_);
            robots_[s.robot_id().to_string()].state = s;
        };
        dds::ReaderOptions<msg::FloatIndex> indices;
        indices.on_sample = [this](const msg::FloatIndex& f, const auto& info) {
            if (!info.valid_data) return;
            std::lock_guard lock(mutex_);
            robots_[f.robot_id().to_string()].index = f;
        };
        dds::ReaderOptions<msg::DispatchStatus> dispatch;
        dispatch.on_sample = [this](const msg::DispatchStatus& d, const auto& info) {
            if (!info.valid_data) return;
            std::lock_guard lock(mutex_);
            dispatch_ = d;
        };
        dds::ReaderOptions<msg::OperatorStatus> operators;
        operators.on_sample = [this](const msg::OperatorStatus& o, const auto& info) {
            if (!info.valid_data) return;
            std::lock_guard lock(mutex_);
            operators_[o.operator_id().to_string()] = o;
        };
        auto a = participant_->create_reader<msg::RobotState>(std::move(states));
        auto b = participant_->create_reader<msg::FloatIndex>(std::move(indices));
        auto c = participant_->create_reader<msg::DispatchStatus>(std::move(dispatch));
        auto d = participant_->create_reader<msg::OperatorStatus>(std::move(operators));
        if (!a || !b || !c || !d) return Error{"the demo's view cannot subscribe to the fleet's topics"};
        states_.emplace(std::move(a).value());
        indices_.emplace(std::move(b).value());
        dispatch_reader_.emplace(std::move(c).value());
        operators_reader_.emplace(std::move(d).value());
        return success();
    }

    std::string render(double elapsed_s) const {
        std::lock_guard lock(mutex_);
        std::string out = fmt::format("armada demo — {:.0f} s   (Ctrl-C stops it and prints the summary)\n", elapsed_s);
        out += fmt::format("{:<14} {:<12} {:>7} {:>5}  {:>8} {:>8}  {}\n", "robot", "mode", "episode", "step", "λ", "Λ",
                           "operator");
        for (const auto& [id, r] : robots_) {
            const std::string index = r.index ? fmt::format("{:.4f}", r.index->index()) : "-";
            const std::string threshold =
                r.index && r.index->has_threshold() ? fmt::format("{:.4f}", r.index->threshold()) : "-";
            out += fmt::format("{:<14} {:<12} {:>7} {:>5}  {:>8} {:>8}  {}\n", id,
                               r.state ? mode_name(r.state->mode()) : "-", r.state ? r.state->episode().episode() : 0,
                               r.state ? r.state->step() : 0, index, threshold,
                               r.state ? r.state->operator_id().to_string() : "");
        }
        if (dispatch_) {
            out +=
                fmt::format("queue: {} waiting, {} active, {} served; wait p50 {:.0f} ms\n", dispatch_->queue_length(),
                            dispatch_->active(), dispatch_->served(), dispatch_->wait_p50_ms());
        }
        for (const auto& [id, o] : operators_) {
            const char* state = o.state() == msg::OPERATOR_IDLE   ? "idle"
                                : o.state() == msg::OPERATOR_BUSY ? "busy"
                                                                  : "away";
            out += fmt::format("operator {}: {}{}\n", id, state,
                               o.state() == msg::OPERATOR_BUSY ? " with " + o.robot_id().to_string() : "");
        }
        return out;
    }

private:
    struct Robot {
        std::optional<msg::RobotState> state;
        std::optional<msg::FloatIndex> index;
    };
    std::shared_ptr<dds::Participant> participant_;
    std::optional<dds::Reader<msg::RobotState>> states_;
    std::optional<dds::Reader<msg::FloatIndex>> indices_;
    std::optional<dds::Reader<msg::DispatchStatus>> dispatch_reader_;
    std::optional<dds::Reader<msg::OperatorStatus>> operators_reader_;
    mutable std::mutex mutex_;
    std::map<std::string, Robot> robots_;
    std::optional<msg::DispatchStatus> dispatch_;
    std::map<std::string, msg::OperatorStatus> operators_;
};

nlohmann::json optional(const std::optional<double>& v) {
    return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

// One kind of label over every task and round: per (task, round) the group
// of the detector that raised the alerts (FLOAT, else a supervisor's).
analysis::DetectionMetrics fleet_metrics(const std::vector<analysis::DetectionMetrics>& all) {
    std::map<std::pair<std::string, std::string>, analysis::DetectionMetrics> primary;
    const auto rank = [](const std::string& d) { return d == "float" ? 0 : d == "human" ? 1 : d == "none" ? 2 : 3; };
    for (const auto& g : all) {
        auto [at, fresh] = primary.try_emplace({g.task, g.policy_version}, g);
        if (!fresh && rank(g.detector) < rank(at->second.detector)) at->second = g;
    }
    std::vector<analysis::DetectionMetrics> groups;
    for (auto& [key, g] : primary) {
        g.detector = "fleet";
        groups.push_back(g);
    }
    return analysis::combine(groups, "fleet");
}

// One kind of label's figures under the demo's names (README): success_rate
// is done in the end, with help; policy_success_rate the policy's alone.
nlohmann::json detection_summary(const analysis::DetectionMetrics& m) {
    const auto all = analysis::to_json(m);
    nlohmann::json summary;
    for (const char* key : {"labels", "episodes", "failures", "successes", "true_positives", "false_positives", "tpr",
                            "tpr_interval", "tnr", "tnr_interval", "accuracy", "accuracy_interval", "weighted_accuracy",
                            "weighted_accuracy_interval", "sample_tnr", "sample_tnr_interval"}) {
        summary[key] = all[key];
    }
    summary["success_rate"] = all["final_success_rate"];
    summary["success_rate_interval"] = all["final_success_rate_interval"];
    summary["policy_success_rate"] = all["success_rate"];
    summary["policy_success_rate_interval"] = all["success_rate_interval"];
    summary["unlabelled"] = m.unlabelled + m.unfinished + m.discarded;
    return summary;
}

// The fleet's numbers: detection against the ground truth where the
// recording has it (else the operators' labels, and `labels` says so), the
// operators' labels under their own key, and the fleet's work over every
// recorded episode.
nlohmann::json fleet_summary(const analysis::Analysis& a) {
    const auto operators = fleet_metrics(a.operator_groups);
    const auto m = a.truth_groups.empty() ? operators : fleet_metrics(a.truth_groups);
    nlohmann::json summary = detection_summary(m);
    // The fleet's work counts every recorded episode, whatever its labels.
    const auto& f = a.fleet;
    double busy_s = 0.0;
    for (const auto& o : f.operators) busy_s += o.busy_s;
    summary.update({{"operator_labels", detection_summary(operators)},
                    {"recorded_episodes", f.episodes},
                    {"intervention_rate", optional(f.human_intervention_rate)},
                    {"intervention_rate_interval", to_json(f.human_intervention_interval)},
                    {"operator_occupancy", optional(f.occupancy)},
                    {"rewinds", f.rewinds},
                    {"takeovers", f.takeovers},
                    {"steps", f.steps},
                    {"human_steps", f.human_steps},
                    {"operator_busy_s", busy_s},
                    {"duration_s", static_cast<double>(f.end_ns - f.start_ns) / 1e9},
                    {"queue_wait_p50_ms", f.queue_wait_ms.p50},
                    {"alert_latency_p50_ms", f.alert_latency_ms.p50}});
    if (!a.thresholds.empty()) {
        std::map<std::string, std::pair<double, double>> deltas;  // per calibration: first and last δ
        for (const auto& t : a.thresholds) {
            const std::string key = t.task + "/" + t.policy_version + "/" + t.detector;
            auto [at, fresh] = deltas.try_emplace(key, t.delta, t.delta);
            at->second.second = t.delta;
        }
        nlohmann::json calibrations = nlohmann::json::object();
        for (const auto& [key, d] : deltas) calibrations[key] = {{"delta_first", d.first}, {"delta_last", d.second}};
        summary["calibrations"] = calibrations;
    }
    return summary;
}

}  // namespace

Result<bool> seed_calibration(const std::vector<std::string>& calibrate, const std::string& rollouts,
                              const std::string& log) {
    auto records = sim::read_episodes(rollouts);
    if (!records) return records.error();
    if (std::none_of(records->begin(), records->end(), [](const auto& r) { return r.success; })) return false;
    if (auto done = run_self(calibrate, log); !done) return done.error();
    return true;
}

Result<nlohmann::json> run(const DemoOptions& o, const std::function<bool()>& stop, std::ostream& view) {
    const fs::path out = o.output;
    std::error_code ec;
    fs::create_directories(out / "logs", ec);
    if (ec) return Error{fmt::format("--output {}: cannot create: {}", o.output, ec.message())};
    const std::string setup_log = (out / "logs" / "setup.log").string();
    const bool prepared = !o.prepared.empty();
    const std::string state_file = prepared ? o.calibration_file : (out / "calibration.yaml").string();
    if (!prepared) fs::remove(state_file, ec);
    const std::vector<std::string> dds{"--domain", std::to_string(o.domain), "--profile", o.profile};

    // Demonstrations, the expert library and a calibration per task (the simulation's, as in docs/sim.md).
    std::string libraries;
    std::map<std::string, int> max_steps;
    std::map<std::string, PreparedTask> tasks = o.prepared;
    for (const auto& task : o.tasks) {
        if (!prepared) {
            const std::string t = (out / task).string();
            std::string policy_file;
            if (o.policy == "learned") {
                policy::ScriptedPolicyRequest request;
                request.task = task;
                request.engine = o.engine;
                request.demonstrations = o.policy_demonstrations;
                request.recording_progress = [&](int done, int total) {
                    if (done % 20 == 0 || done == total) {
                        view << fmt::format("preparing {}: recording the demonstrations, {}/{}\n", task, done, total)
                             << std::flush;
                    }
                };
                request.training.epochs = o.policy_epochs;
                request.training.progress = [&](int done, int total, double loss) {
                    view << fmt::format("preparing {}: training the policy, epoch {}/{} (loss {:.3f})\n", task, done,
                                        total, loss)
                         << std::flush;
                };
                request.cache_dir = o.cache_dir;
                view << fmt::format("preparing {}: the learned policy ({} demonstrations; trained once, then cached)\n",
                                    task, o.policy_demonstrations)
                     << std::flush;
                auto cached = policy::scripted_task_policy(request);
                if (!cached) return Error{fmt::format("{}: the learned policy: {}", task, cached.error().message)};
                policy_file = cached->path;
            } else if (o.policy != "nearest_neighbour") {
                return Error{fmt::format("policy: unknown policy '{}' (learned or nearest_neighbour)", o.policy)};
            }
            const std::string engine(sim::engine_name(o.engine));
            std::vector<std::string> demos{"sim",     "demos", "--task", task, "--engine", engine,
                                           "--count", "30",    "--seed", "1",  "--output", t + "/demos"};
            // The demonstrations cap the rollouts at the library's length.
            std::vector<std::string> rollouts{"sim",     "rollouts",   "--task",   task,
                                              "--count", "40",         "--seed",   "5000",
                                              "--demos", t + "/demos", "--output", t + "/calibration"};
            if (!policy_file.empty()) {
                // The library in the policy's latent; the policy runs the calibration rollouts.
                demos.insert(demos.end(), {"--policy", policy_file});
                rollouts.insert(rollouts.end(), {"--policy", policy_file});
            }
            view << fmt::format("preparing {}: demonstrations, calibration rollouts\n", task) << std::flush;
            for (const auto& step : {demos, rollouts}) {
                if (auto done = run_self(step, setup_log); !done) return done.error();
            }
            auto calibrated = seed_calibration({"sim", "calibrate", "--demos", t + "/demos", "--rollouts",
                                                t + "/calibration", "--state-file", state_file},
                                               t + "/calibration", setup_log);
            if (!calibrated) return calibrated.error();
            if (!*calibrated) {
                view << fmt::format(
                            "preparing {}: no calibration rollout succeeded; FLOAT calibrates on the fleet's first "
                            "successes\n",
                            task)
                     << std::flush;
            }
            tasks[task] = {t + "/demos", t + "/demos/experts", policy_file};
        }
        if (!tasks.contains(task)) return Error{fmt::format("task {}: no prepared policy", task)};
        auto library = float_core::ExpertLibrary::load(tasks[task].experts);
        if (!library) return library.error();
        max_steps[task] = library->max_length();
        libraries += fmt::format("  - {{task: {}, policy_version: {}, path: {}}}\n", task, o.policy_version,
                                 tasks[task].experts);
    }
    const bool detector = o.supervision == Supervision::detector;
    const std::string dds_yaml = fmt::format("dds: {{domain_id: {}, profile: {}}}\n", o.domain, o.profile);
    std::ofstream(out / "float.yaml") << dds_yaml << "calibration: {state_file: " << state_file << "}\nlibraries:\n"
                                      << libraries;
    std::ofstream(out / "dispatch.yaml") << dds_yaml;

    std::vector<Child> services, robots;
    const auto start = [&](const std::string& name, const std::vector<std::string>& args) -> Result<Child> {
        auto pid = spawn_process(self_executable(), args, (out / "logs" / (name + ".log")).string());
        if (!pid) return pid.error();
        return Child{name, pid.value()};
    };
    const auto fail = [&](const Error& e) -> Result<nlohmann::json> {
        stop_and_wait(robots);
        stop_and_wait(services);
        return e;
    };
    std::vector<std::string> record{"record", "--output", (out / "recordings").string()};
    record.insert(record.end(), dds.begin(), dds.end());
    std::vector<std::pair<std::string, std::vector<std::string>>> service_commands{
        {"record", record}, {"dispatch", {"dispatch", "--config", (out / "dispatch.yaml").string()}}};
    if (detector) {
        service_commands.emplace_back(
            "float", std::vector<std::string>{"float", "serve", "--config", (out / "float.yaml").string()});
    } else {
        std::vector<std::string> supervise{"sim", "supervise"};
        supervise.insert(supervise.end(), dds.begin(), dds.end());
        service_commands.emplace_back("supervisor", supervise);
    }
    const std::string judgement_error = fmt::format("{}", o.judgement_error);
    std::vector<std::string> review{"sim",           "review", "--judgement-error",
                                    judgement_error, "--seed", std::to_string(o.seed)};
    review.insert(review.end(), dds.begin(), dds.end());
    service_commands.emplace_back("reviewer", review);
    for (int k = 1; k <= o.operators; ++k) {
        std::vector<std::string> args{"operator", "--id", fmt::format("op{}", k)};
        if (!(o.gui_operator && k == 1)) {
            args.insert(args.end(), {"--headless", "--simulated", "--judgement-error", judgement_error,
                                     "--judgement-seed", std::to_string(o.seed + static_cast<std::uint32_t>(k))});
        }
        args.insert(args.end(), dds.begin(), dds.end());
        service_commands.emplace_back(fmt::format("op{}", k), args);
    }
    for (const auto& [name, args] : service_commands) {
        auto child = start(name, args);
        if (!child) return fail(child.error());
        services.push_back(child.value());
    }
    const sim::FailureOptions failures = sim::standard_failure_mix();
    for (int r = 0; r < o.robots; ++r) {
        const std::string task = o.tasks[static_cast<std::size_t>(r) % o.tasks.size()];
        const std::string id = fmt::format("robot_{}", r + 1);
        const fs::path config = out / (id + ".yaml");
        std::ofstream(config) << fmt::format(
            "robot_id: {}\ntask: {}\npolicy_version: {}\ncontrol_rate_hz: {}\nmax_steps: {}\nepisodes: {}\n"
            "pause_between_episodes_s: 0.3\ndata_dir: {}/store\n"
            "start: {{wait_for_observers: 1, wait_for_detector: {}, timeout_s: 20}}\n"
            "{}sim:\n  engine: {}\n  demos: {}\n  seed: {}\n  failures: {}\n{}",  // JSON is YAML
            id, task, o.policy_version, o.rate_hz, max_steps[task], o.episodes_per_robot, out.string(), detector,
            tasks[task].policy_file.empty() ? ""
                                            : "policy:\n  kind: torchscript\n  file: " + tasks[task].policy_file + "\n",
            sim::engine_name(o.engine), tasks[task].demos, o.seed + 100 * static_cast<std::uint32_t>(r),
            sim::failure_json(failures).dump(), dds_yaml);
        auto child = start(id, {"robot", "--config", config.string(), "--json"});
        if (!child) return fail(child.error());
        robots.push_back(child.value());
    }

    FleetWatch watch;
    if (auto watching = watch.start(o.domain, o.profile); !watching) return fail(watching.error());
    const auto began = std::chrono::steady_clock::now();
    auto last_line = began;
    while (!stop()) {
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
        bool all_done = true;
        for (auto& r : robots) all_done = exited(r) && all_done;
        if (all_done || (o.duration_s > 0 && elapsed >= o.duration_s)) break;
        for (auto& s : services) {
            if (exited(s))
                return fail(
                    Error{fmt::format("{} stopped unexpectedly; see {}/logs/{}.log", s.name, o.output, s.name)});
        }
        if (o.live_view) {
            view << "\033[H\033[2J" << watch.render(elapsed) << std::flush;
        } else if (std::chrono::steady_clock::now() - last_line > std::chrono::seconds(10)) {
            view << fmt::format("demo: {:.0f} s\n", elapsed) << std::flush;
            last_line = std::chrono::steady_clock::now();
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the view's refresh period
    }
    // Robots first (an episode in progress ends as stopped), then the services; the recorder last.
    stop_and_wait(robots);
    std::vector<Child> last{services.front()};
    services.erase(services.begin());
    stop_and_wait(services);
    stop_and_wait(last);

    view << "analysing the recording\n" << std::flush;
    auto files = recording::recording_files({(out / "recordings").string()});
    if (!files) return files.error();
    auto loaded = recording::load(files.value(), {.observations = false, .progress = {}});
    if (!loaded) return loaded.error();
    const auto analysis = analysis::analyze(loaded.value());
    if (o.export_dataset) std::ofstream(out / "report.html") << analysis::render_html(analysis, {"armada demo", 60});
    std::ofstream(out / "analysis.json") << analysis::to_json(analysis).dump(2) << '\n';

    nlohmann::json summary = fleet_summary(analysis);
    exporter::Selection selection;
    auto stored = o.export_dataset ? exporter::from_store((out / "store").string(), selection)
                                   : Result<exporter::Collected>(Error{"no export asked for"});
    std::string dataset;
    if (stored && !stored->episodes.empty()) {
        exporter::ExportOptions options;
        options.overwrite = true;
        if (auto written = exporter::write_replay_buffer((out / "dataset.zarr").string(), stored->episodes, options);
            written) {
            dataset = (out / "dataset.zarr").string();
            summary["dataset_rows"] = written->rows;
        } else {
            spdlog::warn("the training export failed: {}", written.error().message);
        }
    }
    // A Foxglove layout for this fleet, to open the recording with (docs/record.md).
    record::LayoutOptions layout_options;
    for (int r = 1; r <= o.robots; ++r) layout_options.robots.push_back(fmt::format("robot_{}", r));
    for (int k = 1; k <= o.operators; ++k) layout_options.operators.push_back(fmt::format("op{}", k));
    if (auto layout = record::foxglove_layout(layout_options); layout) {
        std::ofstream file(out / "foxglove_layout.json");
        file << layout->dump(2) << '\n';
        if (file.flush()) summary["foxglove_layout"] = (out / "foxglove_layout.json").string();
    }
    summary["recordings"] = files.value();
    summary["report"] = o.export_dataset ? (out / "report.html").string() : std::string();
    summary["dataset"] = dataset;
    summary["logs"] = (out / "logs").string();
    std::ofstream(out / "summary.json") << summary.dump(2) << '\n';
    return summary;
}

}  // namespace armada::demo
