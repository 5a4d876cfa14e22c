#pragma once

// `armada float serve`'s configuration (docs/configuration.md, "float").

#include <array>
#include <string>
#include <vector>

#include "armada/config/common_settings.hpp"
#include "armada/config/yaml_reader.hpp"

namespace armada::config {

struct ExpertLibrarySettings {
    std::string task;
    std::string policy_version;
    std::string path;          // folder of .npy demonstrations
    std::string inherit_from;  // policy version whose calibration seeds this one
};

// stac needs the robot's action samples.
enum class DetectorKind { float_ot, stac, nearest_neighbour };
inline constexpr std::array<Choice<DetectorKind>, 3> detector_kinds{
    {{"float", DetectorKind::float_ot},
     {"stac", DetectorKind::stac},
     {"nearest_neighbour", DetectorKind::nearest_neighbour}}};
// min: the paper's; balanced_argmin: the authors' release.
enum class ExpertSelection { minimum, balanced_argmin };
inline constexpr std::array<Choice<ExpertSelection>, 2> expert_selections{
    {{"min", ExpertSelection::minimum}, {"balanced_argmin", ExpertSelection::balanced_argmin}}};
// reference: float64, cold-started as POT.
enum class Precision { fast, reference };
inline constexpr std::array<Choice<Precision>, 2> precisions{
    {{"fast", Precision::fast}, {"reference", Precision::reference}}};

// One detector the FLOAT service runs on every episode (FloatIndex.detector = name).
struct DetectorSettings {
    std::string name = "float";  // at most 32 characters
    DetectorKind kind = DetectorKind::float_ot;
    double epsilon = 0.1;  // entropic regularisation on the 1 - cos cost
    int max_iterations = 1000;
    double tolerance = 1e-9;       // reference precision: POT's L2 marginal error
    double fast_tolerance = 1e-4;  // fast precision: L1 marginal error (lambda within ~1e-5)
    double budget_ms = 0.0;        // per evaluation; 0: none
    ExpertSelection expert_selection = ExpertSelection::minimum;
    Precision precision = Precision::fast;
    int stride = 1;             // evaluate every stride-th step
    double rewind_ratio = 0.2;  // epsilon_r of the rewind rule
};

struct FloatServiceConfig {
    CommonSettings common;
    std::string service_id = "float";
    int workers = 2;
    std::vector<DetectorSettings> detectors{DetectorSettings{}};
    // Which detectors raise FailureAlerts: "any" (the OR-combination) or one
    // detector's name (the others run as shadows: indices and calibration only).
    std::string alert_when = "any";
    double delta_initial = 10.0;  // percent
    double delta_step = 2.5;      // percent per false alarm / missed failure
    std::string state_file = "float-calibration.yaml";
    bool calibration_frozen = false;  // verdicts change nothing (evaluations at a fixed threshold)
    double false_alarm_margin = 0.1;  // MonitorSettings::false_alarm_margin
    // A sample older than this on arrival is replayed history (a restart, a
    // reconnect): every step is evaluated. Fresher ones are live: when the
    // service falls behind, the newest is evaluated and the rest counted.
    double replay_age_ms = 500.0;
    std::vector<std::string> robots;  // robots served; empty: any robot
    // Who may judge an episode outside a session of theirs (calibration
    // takes their verdicts); an operator's verdict counts for its own sessions.
    std::vector<std::string> reviewers{"reviewer"};
    int max_robots = 128;
    std::vector<ExpertLibrarySettings> libraries;
    // Libraries not listed are looked up as <library_root>/<task>/<policy_version>/; empty: off.
    std::string library_root;
};

Result<FloatServiceConfig> load_float_config(const std::string& path);

}  // namespace armada::config
