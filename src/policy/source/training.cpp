// What training does without LibTorch: the data's normalisation and targets, the report and metadata.

#include "armada/policy/training.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace armada::policy {

nlohmann::json TrainingReport::to_json() const {
    return {{"rows", rows},
            {"episodes", episodes},
            {"training_rows", training_rows},
            {"validation_rows", validation_rows},
            {"epochs", epochs},
            {"first_loss", first_loss},
            {"final_loss", final_loss},
            {"validation_loss", validation_loss ? nlohmann::json(*validation_loss) : nlohmann::json(nullptr)},
            {"seconds", seconds}};
}

nlohmann::json training_metadata(const std::string& task, const std::string& version, const nlohmann::json& trained_on,
                                 const zarr::ReplayBuffer& data, const TrainingReport& report,
                                 const TrainingOptions& options, const nlohmann::json& lineage) {
    nlohmann::json training = report.to_json();
    training["seed"] = options.seed;
    training["learning_rate"] = options.learning_rate;
    training["batch_size"] = options.batch_size;
    nlohmann::json metadata{
        {"task", task}, {"version", version}, {"trained_on", trained_on}, {"training", training}, {"lineage", lineage}};
    std::set<std::string> engines;
    if (data.episodes.is_array()) {
        for (const auto& tags : data.episodes) {
            if (tags.is_object() && tags.contains("engine") && tags["engine"].is_string()) {
                engines.insert(tags["engine"].get<std::string>());
            }
        }
    }
    if (engines.size() == 1) metadata["engine"] = *engines.begin();
    return metadata;
}

StepAction step_action(const zarr::ReplayBuffer& data, std::size_t row) {
    return {static_cast<float>(data.action[row * 10 + 0] - data.tcp_pose[row * 9 + 0]),
            static_cast<float>(data.action[row * 10 + 1] - data.tcp_pose[row * 9 + 1]),
            static_cast<float>(data.action[row * 10 + 2] - data.tcp_pose[row * 9 + 2]),
            static_cast<float>(data.action[row * 10 + 9])};
}

Normalisation normalisation_of(const zarr::ReplayBuffer& data) {
    Normalisation n;
    const double rows = std::max<double>(1.0, static_cast<double>(data.rows));
    std::array<double, proprio_size> sum{}, squares{};
    std::array<double, 3> action_squares{};
    for (std::size_t r = 0; r < data.rows; ++r) {
        for (std::size_t k = 0; k < proprio_size; ++k) {
            const double v = k < 9 ? data.tcp_pose[r * 9 + k] : data.gripper[r];
            sum[k] += v;
            squares[k] += v * v;
        }
        const StepAction a = step_action(data, r);
        for (std::size_t k = 0; k < 3; ++k) action_squares[k] += static_cast<double>(a[k]) * static_cast<double>(a[k]);
    }
    for (std::size_t k = 0; k < proprio_size; ++k) {
        const double mean = sum[k] / rows;
        n.proprio_mean[k] = static_cast<float>(mean);
        n.proprio_std[k] = static_cast<float>(std::sqrt(std::max(0.0, squares[k] / rows - mean * mean)));
    }
    // Displacements keep zero at zero (a still arm), scaled by their spread; the gripper maps [0, 1] to [-1, 1].
    for (std::size_t k = 0; k < 3; ++k) {
        n.action_offset[k] = 0.0F;
        n.action_scale[k] = static_cast<float>(std::sqrt(action_squares[k] / rows));
    }
    n.action_offset[3] = 0.5F;
    n.action_scale[3] = 0.5F;
    return n;
}

}  // namespace armada::policy
