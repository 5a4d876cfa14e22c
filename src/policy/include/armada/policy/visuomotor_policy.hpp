#pragma once

// A learned visuomotor policy: both cameras through a small CNN encoder (with
// spatial-softmax keypoints) plus proprioception -> the latent (FLOAT's
// embedding) -> a Gaussian-mixture head over action chunks, from which many
// chunks can be sampled (STAC's input). A TorchScript module defined and
// trained from C++; the saved file is its whole contract (docs/policy.md):
// normalisation, shape and metadata travel inside it, and Python loads it
// with torch.jit.load. LibTorch stays behind this header, in a module of its
// own (armada-torch): create() and load() say so when it is not installed.

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "armada/common/result.hpp"

namespace armada::policy {

// Step action: end-effector displacement (metres) and gripper command (0 open, 1 closed).
using StepAction = std::array<float, 4>;
using ActionChunk = std::vector<StepAction>;

constexpr int proprio_size = 10;  // tcp xyz, rot6d, gripper: the ReplayBuffer's tcp_pose and gripper
constexpr int action_size = 4;

struct PolicyShape {
    int embedding_dim = 64;  // the latent FLOAT watches (64-512)
    int horizon = 8;         // actions per predicted chunk
    int image_size = 64;     // both images are pooled to this square size inside the model
    int channels = 32;       // CNN width
    int hidden = 256;        // MLP width
    int modes = 5;           // mixture components

    Result<void> check() const;
};

// What the model normalises with, taken from the training data when it is made.
struct Normalisation {
    std::array<float, proprio_size> proprio_mean{};
    std::array<float, proprio_size> proprio_std{};
    std::array<float, action_size> action_offset{};
    std::array<float, action_size> action_scale{};
};

struct Observation {
    cv::Mat side, wrist;  // CV_8UC3 BGR, as the cameras give them (any equal size)
    std::array<float, proprio_size> proprio{};
};

// The head's mixture for one observation, in action units.
struct ChunkMixture {
    std::vector<double> weights;  // per mode, summing to 1
    std::vector<ActionChunk> means, stds;

    // A chunk: a mode drawn by its weight, plus `temperature` x its spread.
    ActionChunk sample(std::mt19937& rng, double temperature) const;
    // The heaviest mode's mean: what a robot executes (switching between
    // modes from one chunk to the next would make it dither).
    const ActionChunk& most_likely() const;
};

class VisuomotorPolicy {
public:
    // Fresh weights drawn from `seed`.
    static Result<VisuomotorPolicy> create(const PolicyShape& shape, const Normalisation& normalisation,
                                           std::uint32_t seed);
    // A TorchScript file written by save() (or by Python following docs/policy.md).
    static Result<VisuomotorPolicy> load(const std::string& path);
    Result<void> save(const std::string& path) const;

    const PolicyShape& shape() const { return shape_; }
    // Free-form facts saved with the model (armada.json in the file): task,
    // data, training, lineage.
    const nlohmann::json& metadata() const { return metadata_; }
    void set_metadata(nlohmann::json metadata) { metadata_ = std::move(metadata); }

    Result<std::vector<float>> encode(const Observation& observation) const;
    Result<ChunkMixture> decode(const std::vector<float>& latent) const;

    // A deep copy with its own weights (fine-tuning starts from one).
    VisuomotorPolicy clone() const;

    struct Module;  // the TorchScript module (source/torch/module.hpp)

private:
    friend struct PolicyInternals;  // LibTorch's side, in its module (source/torch_engine.hpp)
    VisuomotorPolicy() = default;
    PolicyShape shape_;
    nlohmann::json metadata_ = nlohmann::json::object();
    std::shared_ptr<Module> module_;  // shared by copies: inference does not change it
};

// What makes two builds' policies differ for the same data: the network's
// source, the loss constants and the file format (the cache keys on it).
std::string network_fingerprint();

// Sets the number of threads LibTorch uses in this process (training: every
// core; a robot's inference: one, beside the rest of the node), now or when
// LibTorch's module loads.
void set_threads(int threads);

}  // namespace armada::policy
