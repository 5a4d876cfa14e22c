// The simulator's budget: R robots at 10 Hz, each step the scripted expert's
// action, 0.1 s of physics and both cameras rendered, episodes restarting as
// they end (scene compile and render-context creation included); robot r
// runs task r: pick_place, push, drawer (the planar world has the first two). Measured
// as process CPU time (every thread, Mesa's rasteriser threads too) per
// second of robot time: the share of one core the fleet's simulation needs.
// The planar world runs the same loop in the same run as the baseline.
// Episode outcomes are the simulator's ground truth, with Wilson intervals.

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <time.h>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <vector>

#include "armada/common/estimate.hpp"
#include "armada/common/statistics.hpp"
#include "armada/sim/camera.hpp"
#include "armada/sim/controllers.hpp"
#include "armada/sim/episodes.hpp"

namespace {

using namespace armada;
using Clock = std::chrono::steady_clock;

double process_cpu_seconds() {
    timespec now{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &now);
    return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

double ms_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

struct Robot {
    sim::Task task;
    std::uint32_t seed;
    sim::World world;
    sim::ScriptedExpert expert;
    int steps = 0;
};

Robot start_robot(sim::Task task, std::uint32_t seed, sim::Engine engine) {
    std::mt19937 rng(seed);
    return Robot{task, seed, sim::World(task, seed, {}, engine), sim::ScriptedExpert(sim::random_style(rng), seed)};
}

nlohmann::json run_engine(sim::Engine engine, int robots, double seconds, int size) {
    const int ticks = static_cast<int>(seconds / sim::World::dt);
    const double cpu_start = process_cpu_seconds();
    const auto wall_start = Clock::now();
    std::vector<Robot> fleet;
    std::uint32_t next_seed = 5000;
    // Robot r runs task r (mod the engine's tasks): the drawer is MuJoCo's only.
    const std::vector<sim::Task> tasks = engine == sim::Engine::mujoco
                                             ? std::vector{sim::Task::pick_place, sim::Task::push, sim::Task::drawer}
                                             : std::vector{sim::Task::pick_place, sim::Task::push};
    for (int r = 0; r < robots; ++r) {
        fleet.push_back(start_robot(tasks[static_cast<std::size_t>(r) % tasks.size()], next_seed++, engine));
    }
    std::vector<double> tick_ms;
    std::vector<double> step_ms;
    std::vector<double> render_ms;
    int episodes = 0;
    int successes = 0;
    for (int t = 0; t < ticks; ++t) {
        const auto tick_start = Clock::now();
        for (auto& robot : fleet) {
            const auto step_start = Clock::now();
            robot.world.step(robot.expert.act(robot.world.state()));
            ++robot.steps;
            step_ms.push_back(ms_since(step_start));
            const auto render_start = Clock::now();
            const auto images = sim::render(robot.world.state(), size, size);
            render_ms.push_back(ms_since(render_start));
            if (images.side.empty() || images.wrist.empty()) {
                throw std::runtime_error("a camera returned no frame");
            }
            if (robot.world.success() || robot.steps >= sim::default_max_steps(robot.task)) {
                ++episodes;
                successes += robot.world.success() ? 1 : 0;
                robot = start_robot(robot.task, next_seed++, engine);
            }
        }
        tick_ms.push_back(ms_since(tick_start));
    }
    const double cpu = process_cpu_seconds() - cpu_start;
    const double wall = ms_since(wall_start) / 1000.0;
    return {{"engine", sim::engine_name(engine)},
            {"robots", robots},
            {"robot_seconds", seconds},
            {"camera_size", size},
            {"cpu_seconds", cpu},
            {"cores_needed", cpu / seconds},
            {"wall_seconds", wall},
            {"tick_ms", {{"median", percentile(tick_ms, 50.0)}, {"p99", percentile(tick_ms, 99.0)}}},
            {"step_ms", {{"median", percentile(step_ms, 50.0)}, {"p99", percentile(step_ms, 99.0)}}},
            {"render_ms", {{"median", percentile(render_ms, 50.0)}, {"p99", percentile(render_ms, 99.0)}}},
            {"episodes_finished", episodes},
            {"expert_successes", successes},
            {"expert_success_rate", to_json(wilson(successes, episodes))}};
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Simulator budget: robots at 10 Hz with two cameras each, CPU per second of robot time"};
    int robots = 3;
    double seconds = 60.0;
    int size = 96;
    bool json = false;
    app.add_option("--robots", robots, "Robots simulated side by side")->check(CLI::PositiveNumber);
    app.add_option("--seconds", seconds, "Robot time to simulate per engine")->check(CLI::PositiveNumber);
    app.add_option("--size", size, "Camera frame side, pixels")->check(CLI::Range(8, 256));
    app.add_flag("--json", json, "Print JSON");
    CLI11_PARSE(app, argc, argv);

    nlohmann::json results = nlohmann::json::array();
    try {
        for (const auto engine : {sim::Engine::planar, sim::Engine::mujoco}) {
            std::cerr << fmt::format("{}: {} robots, {} s of robot time...\n", sim::engine_name(engine), robots,
                                     seconds);
            results.push_back(run_engine(engine, robots, seconds, size));
        }
    } catch (const std::exception& error) {
        std::cerr << "sim_bench: " << error.what() << "\n";
        return 1;
    }
    const char* rasteriser_threads = std::getenv("LP_NUM_THREADS");
    nlohmann::json out{
        {"llvmpipe_threads", rasteriser_threads ? rasteriser_threads : "default (one per core)"},
        {"runs", results},
        {"mujoco_over_planar_cpu", results[1]["cpu_seconds"].get<double>() / results[0]["cpu_seconds"].get<double>()}};
    if (json) {
        std::cout << out.dump(2) << "\n";
        return 0;
    }
    for (const auto& r : results) {
        const auto& rate = r["expert_success_rate"];
        const std::string interval = rate.is_null()
                                         ? std::string("no episode finished")
                                         : fmt::format("{:.2f} [{:.2f}, {:.2f}]", rate["value"].get<double>(),
                                                       rate["low"].get<double>(), rate["high"].get<double>());
        std::cout << fmt::format(
            "{:<7} {} robots x 10 Hz, two {}x{} cameras: {:.3f} cores ({:.1f} s CPU for {:.0f} s of robot time); "
            "per tick median {:.2f} ms p99 {:.2f} ms; step {:.2f} ms, render both {:.2f} ms (medians); expert "
            "success {}/{} = {}\n",
            r["engine"].get<std::string>(), r["robots"].get<int>(), size, size, r["cores_needed"].get<double>(),
            r["cpu_seconds"].get<double>(), r["robot_seconds"].get<double>(), r["tick_ms"]["median"].get<double>(),
            r["tick_ms"]["p99"].get<double>(), r["step_ms"]["median"].get<double>(),
            r["render_ms"]["median"].get<double>(), r["expert_successes"].get<int>(), r["episodes_finished"].get<int>(),
            interval);
    }
    std::cout << fmt::format("MuJoCo / planar CPU: {:.1f}x; llvmpipe threads: {}\n",
                             out["mujoco_over_planar_cpu"].get<double>(), out["llvmpipe_threads"].get<std::string>());
    return 0;
}
