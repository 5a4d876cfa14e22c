#pragma once

// The fleet demo: simulated robots, the FLOAT service, the dispatcher,
// simulated (or GUI) operators, a simulated reviewer of the episodes that end
// without a verdict and the recorder as separate armada processes
// over one DDS profile; a live view of the fleet; at the end the summary from
// the recording (the paper's metrics, intervention rate, operator occupancy),
// the HTML report and the training export.

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/sim/engine.hpp"

namespace armada::demo {

// A task's policy and FLOAT library made by the caller (the experiment's rounds).
struct PreparedTask {
    std::string demos;        // nearest neighbour: the simulated policy's data (`armada sim demos` layout)
    std::string experts;      // FLOAT's expert library
    std::string policy_file;  // learned: the TorchScript policy the robots run (then `demos` is unused)
};

// Who notices a failing robot: FLOAT (with rewinds), or a person watching
// every robot full time (Sirius-style, `armada sim supervise`, no rewinds).
enum class Supervision { detector, full_time };

struct DemoOptions {
    int robots = 3;
    int operators = 1;
    std::vector<std::string> tasks{"pick_place", "push"};  // robots take them in turn
    int episodes_per_robot = 4;
    double duration_s = 0.0;  // 0: until every robot ran its episodes
    std::string output;       // everything goes here
    int domain = 77;
    std::string profile = "loopback";
    double rate_hz = 10.0;
    bool gui_operator = false;  // the first operator opens the console window
    bool live_view = true;      // redraw the fleet on the terminal
    // The simulated operators' and reviewer's chance of misjudging (docs/operator.md, "Judgement").
    double judgement_error = 0.0;
    // Set by the experiment; the defaults are the demo's own.
    std::map<std::string, PreparedTask> prepared;  // every task's, or none: the demo prepares them
    std::string calibration_file;                  // with prepared: FLOAT's state file, already calibrated
    std::string policy_version = "v1";
    Supervision supervision = Supervision::detector;
    std::uint32_t seed = 1000;  // robot r's episodes run the scenes of seed + 100 r + n
    sim::Engine engine = sim::Engine::mujoco;
    // The robots' policy when the demo prepares the tasks: learned (the
    // visuomotor policy, trained on first use and cached) or nearest_neighbour.
    std::string policy = "learned";
    int policy_demonstrations = 200;
    int policy_epochs = 30;
    std::string cache_dir;       // empty: the policy cache's default
    bool export_dataset = true;  // dataset.zarr and report.html
};

// Seeds FLOAT's calibration from the `rollouts` folder with `calibrate` (an
// `armada sim calibrate` command line); false, with nothing run, when no
// rollout succeeded: FLOAT then has no threshold, and raises no alert, until
// the fleet's first success.
Result<bool> seed_calibration(const std::vector<std::string>& calibrate, const std::string& rollouts,
                              const std::string& log);

// Runs the demo until it is done, its duration is up or stop() says so; the
// summary is also written to <output>/summary.json.
Result<nlohmann::json> run(const DemoOptions& options, const std::function<bool()>& stop, std::ostream& view);

}  // namespace armada::demo
