#pragma once

// Internal: LibTorch's side of the learned policy lives in a module
// (armada-torch.so, armada/common/companion.hpp) that VisuomotorPolicy and
// train() call through this table, so that the executable links no LibTorch
// and a robot PC without it (its policy in another process) runs the rest.

#include "armada/common/companion.hpp"
#include "armada/policy/training.hpp"
#include "armada/policy/visuomotor_policy.hpp"

namespace armada::policy {

struct TorchEngine {
    const char* abi;  // module_abi()
    Result<VisuomotorPolicy> (*create)(const PolicyShape&, const Normalisation&, std::uint32_t seed);
    Result<VisuomotorPolicy> (*load)(const std::string& path);
    Result<void> (*save)(const VisuomotorPolicy&, const std::string& path);
    VisuomotorPolicy (*clone)(const VisuomotorPolicy&);
    Result<std::vector<float>> (*encode)(const VisuomotorPolicy&, const Observation&);
    Result<ChunkMixture> (*decode)(const VisuomotorPolicy&, const std::vector<float>& latent);
    Result<TrainingReport> (*train)(VisuomotorPolicy&, const zarr::ReplayBuffer&, const TrainingOptions&);
    void (*set_threads)(int threads);
};

inline constexpr Companion torch_companion{"armada-torch.so", "armada_torch_module", "LibTorch's policy engine",
                                           "armada-torch", "torch"};

// The module's table, loaded once (with the threads set_threads asked for).
Result<const TorchEngine*> torch_engine();

// What the module's functions use to build and open a VisuomotorPolicy.
struct PolicyInternals {
    static VisuomotorPolicy make(const PolicyShape& shape, nlohmann::json metadata,
                                 std::shared_ptr<VisuomotorPolicy::Module> module) {
        VisuomotorPolicy policy;
        policy.shape_ = shape;
        policy.metadata_ = std::move(metadata);
        policy.module_ = std::move(module);
        return policy;
    }
    static VisuomotorPolicy::Module& module(const VisuomotorPolicy& policy) { return *policy.module_; }
};

// The module's functions (torch/), the table's entries.
Result<VisuomotorPolicy> torch_create(const PolicyShape& shape, const Normalisation& normalisation, std::uint32_t seed);
Result<VisuomotorPolicy> torch_load(const std::string& path);
Result<void> torch_save(const VisuomotorPolicy& policy, const std::string& path);
VisuomotorPolicy torch_clone(const VisuomotorPolicy& policy);
Result<std::vector<float>> torch_encode(const VisuomotorPolicy& policy, const Observation& observation);
Result<ChunkMixture> torch_decode(const VisuomotorPolicy& policy, const std::vector<float>& latent);
Result<TrainingReport> torch_train(VisuomotorPolicy& policy, const zarr::ReplayBuffer& data,
                                   const TrainingOptions& options);
void torch_set_threads(int threads);

}  // namespace armada::policy
