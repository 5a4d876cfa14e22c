// FLOAT as the robots saw it: a live simulated fleet (robot nodes, the FLOAT
// service, the dispatcher and teleoperating simulated operators, each its own
// `armada` process over DDS) runs episodes with the failure rates of
// docs/sim.md; then the robots' episode stores give TPR and TNR per task,
// rewind distances and the time from alert to takeover. Beside it, in the same
// run, `armada sim evaluate` on offline rollouts of the same policy and
// calibration: the baseline the live figures should match within noise.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <thread>

#include "armada/common/logging.hpp"
#include "armada/common/process.hpp"
#include "armada/episode_store/episode_store.hpp"
#include "armada/float_core/calibration.hpp"
#include "armada/float_core/expert_library.hpp"

namespace episode_store = armada::episode_store;

namespace {

namespace fs = std::filesystem;

struct Options {
    std::string output = "fleet-eval";
    std::vector<std::string> tasks{"pick_place", "push"};
    int robots_per_task = 4;
    int episodes_per_robot = 25;
    int operators = 4;
    double rate_hz = 50.0;
    int domain = 220;
    bool json = false;
};

const std::vector<std::string> failure_flags{
    "--slip-rate",         "0.1",  "--knock-over-rate",      "0.05", "--stall-rate",  "0.05",
    "--wrong-target-rate", "0.05", "--lighting-change-rate", "0.05", "--distractors", "1"};

// Runs armada to completion, its output into `log`; false on failure.
bool run(const std::vector<std::string>& args, const std::string& log, std::string* out = nullptr) {
    std::string command = fmt::format("'{}'", ARMADA_BINARY);
    for (const auto& a : args) {
        command += fmt::format(" '{}'", a);
    }
    command += " 2>>'" + log + "'";
    FILE* pipe = ::popen(command.c_str(), "r");
    if (pipe == nullptr) {
        return false;
    }
    std::string text;
    char buffer[4096];
    while (std::size_t n = std::fread(buffer, 1, sizeof(buffer), pipe)) {
        text.append(buffer, n);
    }
    const int status = ::pclose(pipe);
    if (out != nullptr) {
        *out = text;
    }
    return status == 0;
}

// A service in the background, its stdout and stderr into `log`.
pid_t start(const std::vector<std::string>& args, const std::string& log) {
    std::vector<std::string> sh{"-c", "exec \"$0\" \"$@\" >'" + log + "' 2>&1", ARMADA_BINARY};
    sh.insert(sh.end(), args.begin(), args.end());
    auto pid = armada::spawn_process("/bin/sh", sh);
    if (!pid) {
        spdlog::error("{}", pid.error().message);
        std::exit(1);
    }
    return pid.value();
}

double mean(const std::vector<double>& v) {
    double sum = 0.0;
    for (double x : v) sum += x;
    return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
}

nlohmann::json spread(const std::vector<double>& v) {
    if (v.empty()) {
        return nullptr;
    }
    return {{"n", v.size()},
            {"mean", mean(v)},
            {"p50", armada::float_core::percentile(v, 50)},
            {"p90", armada::float_core::percentile(v, 90)},
            {"max", armada::float_core::percentile(v, 100)}};
}

struct TaskFigures {
    int episodes = 0;
    int would_fail = 0, detected = 0, would_succeed = 0, quiet = 0, unlabelled = 0;
    int final_success = 0;
    long steps = 0, human_steps = 0;
    std::vector<double> rewind_m, rewound_steps, rewind_s, alert_to_assigned_s, alert_to_takeover_s, alert_latency_ms;
};

nlohmann::json figures_json(const TaskFigures& f) {
    const double tpr = f.would_fail > 0 ? static_cast<double>(f.detected) / f.would_fail : 0.0;
    const double tnr = f.would_succeed > 0 ? static_cast<double>(f.quiet) / f.would_succeed : 0.0;
    const double labelled = f.would_fail + f.would_succeed;
    const double sr = labelled > 0 ? f.would_succeed / labelled : 0.0;
    return {{"episodes", f.episodes},
            {"policy_success_rate", sr},
            {"tpr", tpr},
            {"tnr", tnr},
            {"accuracy", (tpr + tnr) / 2},
            {"weighted_accuracy", tpr * sr + tnr * (1 - sr)},
            {"failures", f.would_fail},
            {"detected", f.detected},
            {"successes", f.would_succeed},
            {"quiet", f.quiet},
            {"unlabelled", f.unlabelled},
            {"final_success_rate", f.episodes > 0 ? static_cast<double>(f.final_success) / f.episodes : 0.0},
            {"human_intervention_rate",
             f.steps > 0 ? static_cast<double>(f.human_steps) / static_cast<double>(f.steps) : 0.0},
            {"rewind_distance_m", spread(f.rewind_m)},
            {"rewound_steps", spread(f.rewound_steps)},
            {"rewind_duration_s", spread(f.rewind_s)},
            {"alert_to_assigned_s", spread(f.alert_to_assigned_s)},
            {"alert_to_takeover_s", spread(f.alert_to_takeover_s)},
            {"alert_latency_ms", spread(f.alert_latency_ms)}};
}

// The episode stores of every robot of a task.
TaskFigures read_figures(const std::string& store, const std::vector<std::string>& robots) {
    TaskFigures f;
    for (const auto& robot_id : robots) {
        for (const auto& folder : armada::episode_store::list_episodes(store, robot_id)) {
            auto log = armada::episode_store::read_episode(folder);
            if (!log || !log->summary) {
                continue;  // interrupted
            }
            const auto& s = *log->summary;
            ++f.episodes;
            const bool alerted = !s["alerts"].empty();
            if (!s.contains("policy_would_succeed")) {
                ++f.unlabelled;
            } else if (s["policy_would_succeed"].get<bool>()) {
                ++f.would_succeed;
                f.quiet += alerted ? 0 : 1;
            } else {
                ++f.would_fail;
                f.detected += alerted ? 1 : 0;
            }
            f.final_success += s.value("task_done", false) ? 1 : 0;  // ground truth: done in the end, helped or not
            f.steps += s["steps"].get<long>();
            f.human_steps += s["intervention_steps"].get<long>();
            for (const auto& e : log->events) {
                if (e["kind"] == "rewind") {
                    f.rewind_m.push_back(e["distance_m"]);
                    f.rewound_steps.push_back(e["from"].get<double>() - e["to"].get<double>());
                    f.rewind_s.push_back(e["duration_s"]);
                } else if (e["kind"] == "assigned") {
                    f.alert_to_assigned_s.push_back(e["since_alert_s"]);
                } else if (e["kind"] == "takeover_start") {
                    f.alert_to_takeover_s.push_back(e["since_alert_s"]);
                }
            }
            // Alert latency: the alerted step's stamp on the robot to the alert's arrival there
            // (FLOAT's evaluation plus two DDS hops).
            for (const auto& alert : s["alerts"]) {
                const int step = alert["step"];
                for (const auto* steps : {&log->rewound, &log->steps}) {
                    for (const auto& record : *steps) {
                        if (record.step == step && record.segment == alert["segment"].get<std::uint32_t>()) {
                            f.alert_latency_ms.push_back(
                                static_cast<double>(alert["received_ns"].get<std::int64_t>() - record.stamp_ns) / 1e6);
                        }
                    }
                }
            }
        }
    }
    return f;
}

int run_eval(const Options& o) {
    const std::string dir = fs::absolute(o.output).string();
    fs::remove_all(dir);
    fs::create_directories(dir + "/logs");
    const std::string log = dir + "/logs/setup.log";
    const std::string state_file = dir + "/calibration.yaml";
    nlohmann::json result{{"robots_per_task", o.robots_per_task},
                          {"episodes_per_robot", o.episodes_per_robot},
                          {"operators", o.operators},
                          {"control_rate_hz", o.rate_hz}};
    std::map<std::string, int> max_steps;
    std::string libraries;
    for (const auto& task : o.tasks) {
        const std::string t = dir + "/" + task;
        spdlog::info("{}: 30 demonstrations, 100 calibration and 100 offline rollouts", task);
        std::vector<std::string> cal{"sim",    "rollouts", "--task",  task,         "--count",  "100",
                                     "--seed", "5000",     "--demos", t + "/demos", "--output", t + "/calibration"};
        std::vector<std::string> offline{"sim",    "rollouts", "--task",  task,         "--count",  "100",
                                         "--seed", "1000",     "--demos", t + "/demos", "--output", t + "/offline"};
        cal.insert(cal.end(), failure_flags.begin(), failure_flags.end());
        offline.insert(offline.end(), failure_flags.begin(), failure_flags.end());
        std::string evaluation;
        if (!run({"sim", "demos", "--task", task, "--count", "30", "--seed", "1", "--output", t + "/demos"}, log) ||
            !run(cal, log) || !run(offline, log) ||
            !run({"sim", "calibrate", "--demos", t + "/demos", "--rollouts", t + "/calibration", "--state-file",
                  state_file},
                 log) ||
            !run({"sim", "evaluate", "--demos", t + "/demos", "--calibration", t + "/calibration", "--rollouts",
                  t + "/offline", "--json"},
                 log, &evaluation)) {
            spdlog::error("setup of {} failed; see {}", task, log);
            return 1;
        }
        result["offline"][task] = nlohmann::json::parse(evaluation);
        auto library = armada::float_core::ExpertLibrary::load(t + "/demos/experts");
        if (!library) {
            spdlog::error("{}", library.error().message);
            return 1;
        }
        max_steps[task] = library->max_length();  // as the offline rollouts: L
        libraries += fmt::format("  - {{task: {}, policy_version: v1, path: {}/demos/experts}}\n", task, t);
    }
    std::ofstream(dir + "/float.yaml") << fmt::format(
        "dds: {{domain_id: {}, profile: loopback}}\nworkers: 2\n"
        "calibration: {{state_file: {}, frozen: true}}\nlibraries:\n{}",
        o.domain, state_file, libraries);
    std::ofstream(dir + "/dispatch.yaml") << fmt::format("dds: {{domain_id: {}, profile: loopback}}\n", o.domain);

    std::vector<pid_t> services{start({"float", "serve", "--config", dir + "/float.yaml"}, dir + "/logs/float.log"),
                                start({"dispatch", "--config", dir + "/dispatch.yaml"}, dir + "/logs/dispatch.log")};
    for (int k = 1; k <= o.operators; ++k) {
        services.push_back(start({"operator", "--headless", "--simulated", "--id", fmt::format("op{}", k), "--domain",
                                  std::to_string(o.domain), "--profile", "loopback", "--json"},
                                 dir + fmt::format("/logs/op{}.log", k)));
    }
    std::this_thread::sleep_for(std::chrono::seconds(2));  // services up before the first episode (not a test)
    std::map<std::string, std::vector<std::string>> robots;
    std::vector<pid_t> robot_pids;
    int robot_number = 0;
    for (const auto& task : o.tasks) {
        for (int k = 0; k < o.robots_per_task; ++k, ++robot_number) {
            const std::string id = fmt::format("{}_{}", task, k);
            robots[task].push_back(id);
            const std::string config = dir + "/" + id + ".yaml";
            std::ofstream(config) << fmt::format(
                "robot_id: {}\ntask: {}\ncontrol_rate_hz: {}\nmax_steps: {}\nepisodes: {}\n"
                "pause_between_episodes_s: 0.2\ndata_dir: {}/store\n"
                "sim:\n  demos: {}/{}/demos\n  seed: {}\n  failures: {{slip_rate: 0.1, knock_over_rate: 0.05, "
                "stall_rate: 0.05, wrong_target_rate: 0.05, lighting_change_rate: 0.05, distractors: 1}}\n"
                "dds: {{domain_id: {}, profile: loopback}}\n",
                id, task, o.rate_hz, max_steps[task], o.episodes_per_robot, dir, dir, task,
                1000 + k * o.episodes_per_robot, o.domain);
            robot_pids.push_back(start({"robot", "--config", config, "--json"}, dir + "/logs/" + id + ".log"));
        }
    }
    const auto began = std::chrono::steady_clock::now();
    const int total = robot_number * o.episodes_per_robot;
    std::size_t running = robot_pids.size();
    while (running > 0) {
        std::this_thread::sleep_for(std::chrono::seconds(5));
        for (auto& pid : robot_pids) {
            int status = 0;
            if (pid > 0 && ::waitpid(pid, &status, WNOHANG) == pid) {
                pid = -1;
                --running;
            }
        }
        int done = 0;
        for (const auto& [task, ids] : robots) {
            for (const auto& id : ids) {
                done += static_cast<int>(armada::episode_store::list_episodes(dir + "/store", id).size());
            }
        }
        spdlog::info("{} / {} episodes started, {} robots running, {:.0f} s", done, total, running,
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count());
    }
    result["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    for (auto pid : services) {
        armada::terminate_and_wait(pid);
    }
    for (const auto& task : o.tasks) {
        result["live"][task] = figures_json(read_figures(dir + "/store", robots[task]));
    }
    std::ofstream(dir + "/fleet_eval.json") << result.dump(2) << '\n';
    if (o.json) {
        std::cout << result.dump(2) << '\n';
        return 0;
    }
    std::cout << fmt::format("{:<11} {:>9} {:>8} {:>6} {:>6} {:>6} {:>6} {:>10} {:>14} {:>14}\n", "task", "episodes",
                             "policy SR", "TPR", "TNR", "off TPR", "off TNR", "rewind m", "alert->assign",
                             "alert->takeover");
    for (const auto& task : o.tasks) {
        const auto& live = result["live"][task];
        const auto& off = result["offline"][task];
        const auto p50 = [&](const char* key) {
            return live[key].is_null() ? std::string("-") : fmt::format("{:.2f}", live[key]["p50"].get<double>());
        };
        std::cout << fmt::format("{:<11} {:>9} {:>8.2f} {:>6.2f} {:>6.2f} {:>6.2f} {:>6.2f} {:>10} {:>14} {:>14}\n",
                                 task, live["episodes"].get<int>(), live["policy_success_rate"].get<double>(),
                                 live["tpr"].get<double>(), live["tnr"].get<double>(), off["tpr"].get<double>(),
                                 off["tnr"].get<double>(), p50("rewind_distance_m"), p50("alert_to_assigned_s"),
                                 p50("alert_to_takeover_s"));
    }
    std::cout << "details: " << dir << "/fleet_eval.json\n";
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"FLOAT's detection as the robots of a live simulated fleet saw it, against offline rollouts"};
    Options o;
    app.add_option("--output", o.output, "Working folder (replaced)")->capture_default_str();
    app.add_option("--tasks", o.tasks, "Tasks")->capture_default_str();
    app.add_option("--robots-per-task", o.robots_per_task, "Robot nodes per task")->capture_default_str();
    app.add_option("--episodes-per-robot", o.episodes_per_robot, "Episodes each robot runs")->capture_default_str();
    app.add_option("--operators", o.operators, "Simulated operators")->capture_default_str();
    app.add_option("--rate", o.rate_hz, "Control rate (Hz); the simulation steps once per period")
        ->capture_default_str();
    app.add_option("--domain", o.domain, "DDS domain id")->capture_default_str();
    app.add_flag("--json", o.json, "Print the result as JSON");
    CLI11_PARSE(app, argc, argv);
    armada::logging::init({"fleet_eval", "", spdlog::level::info});
    return run_eval(o);
}
