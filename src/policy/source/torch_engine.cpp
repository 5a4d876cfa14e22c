// The learned policy's calls into LibTorch's module (torch_engine.hpp): the
// library's side of the table, which the module never links.

#include "torch_engine.hpp"

#include <fmt/format.h>

#include <atomic>

#include "network.hpp"

namespace armada::policy {

namespace {

// set_threads' last ask and the module once loaded: asking loads nothing (a
// robot node asks whatever its policy), loading applies the ask. Each writes
// its own and then reads the other's, so one of them applies it.
std::atomic<int> wanted_threads{0};
std::atomic<const TorchEngine*> loaded{nullptr};

// A policy exists only once the module has loaded: the table is there.
const TorchEngine& loaded_engine() {
    return *torch_engine().value();
}

}  // namespace

Result<const TorchEngine*> torch_engine() {
    static const Result<const TorchEngine*> engine = []() -> Result<const TorchEngine*> {
        auto table = load_companion(torch_companion);
        if (!table) {
            return table.error();
        }
        const auto* opened = static_cast<const TorchEngine*>(table.value());
        loaded = opened;
        if (const int threads = wanted_threads.load(); threads > 0) opened->set_threads(threads);
        return opened;
    }();
    return engine;
}

std::string network_fingerprint() {
    return fmt::format("{}|{}|{}", network_source, regression_weight, format_version);
}

Result<VisuomotorPolicy> VisuomotorPolicy::create(const PolicyShape& shape, const Normalisation& normalisation,
                                                  std::uint32_t seed) {
    auto engine = torch_engine();
    if (!engine) return engine.error();
    return engine.value()->create(shape, normalisation, seed);
}

Result<VisuomotorPolicy> VisuomotorPolicy::load(const std::string& path) {
    auto engine = torch_engine();
    if (!engine) return Error{fmt::format("{}: {}", path, engine.error().message)};
    return engine.value()->load(path);
}

Result<void> VisuomotorPolicy::save(const std::string& path) const {
    return loaded_engine().save(*this, path);
}

VisuomotorPolicy VisuomotorPolicy::clone() const {
    return loaded_engine().clone(*this);
}

Result<std::vector<float>> VisuomotorPolicy::encode(const Observation& observation) const {
    return loaded_engine().encode(*this, observation);
}

Result<ChunkMixture> VisuomotorPolicy::decode(const std::vector<float>& latent) const {
    return loaded_engine().decode(*this, latent);
}

void set_threads(int threads) {
    if (threads <= 0) return;
    wanted_threads = threads;
    if (const TorchEngine* engine = loaded.load()) engine->set_threads(threads);
}

Result<TrainingReport> train(VisuomotorPolicy& policy, const zarr::ReplayBuffer& data, const TrainingOptions& options) {
    auto engine = torch_engine();
    if (!engine) return engine.error();
    return engine.value()->train(policy, data, options);
}

}  // namespace armada::policy
