#include "armada/policy/policy_cache.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>

#include "armada/policy/sim_policy.hpp"
#include "armada/sim/camera.hpp"
#include "armada/sim/world.hpp"
#include "fingerprint.hpp"

namespace armada::policy {

namespace {

namespace fs = std::filesystem;

std::uint64_t fingerprint(const PolicyRequest& r) {
    Fingerprint f;
    f.add(network_fingerprint());
    f.add(r.task);
    const PolicyShape& s = r.shape;
    for (int v : {s.embedding_dim, s.horizon, s.image_size, s.channels, s.hidden, s.modes, r.camera_width,
                  r.camera_height, r.training.epochs, r.training.batch_size, r.training.shift}) {
        f.add(v);
    }
    f.add(r.training.learning_rate);
    f.add(r.training.weight_decay);
    f.add(r.training.validation_share);
    f.add(r.training.seed);
    for (const auto& d : r.demonstrations) {
        if (!d.expert || !d.success) continue;
        f.add(d.seed);
        for (const auto& step : d.demonstration) {
            f.add(step.action.delta.x());
            f.add(step.action.delta.y());
            f.add(step.action.delta.z());
            f.add(step.action.gripper);
        }
        // The scene before the first action: a new world, no replay of the episode.
        const sim::World start(d.task, d.seed, sim::FailureOptions{}, d.engine);
        const auto first = sim::render(start.state(), r.camera_width, r.camera_height);
        f.add(first.side);
        f.add(first.wrist);
    }
    return f.value();
}

}  // namespace

std::string default_cache_dir() {
    if (const char* dir = std::getenv("ARMADA_CACHE_DIR"); dir != nullptr && *dir != '\0') return dir;
    if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg != nullptr && *xdg != '\0')
        return std::string(xdg) + "/armada";
    if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0')
        return std::string(home) + "/.cache/armada";
    return "/tmp/armada-cache";
}

Result<CachedPolicy> cached_policy(const PolicyRequest& request) {
    if (request.task.empty() ||
        request.task.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") != std::string::npos) {
        return Error{
            fmt::format("policy cache: task name '{}' must be lower-case letters, digits, _ or -", request.task)};
    }
    const std::string dir = (request.cache_dir.empty() ? default_cache_dir() : request.cache_dir) + "/policies";
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return Error{fmt::format("policy cache {}: cannot create: {}", dir, ec.message())};
    const std::string stem = fmt::format("{}/{}-{:016x}", dir, request.task, fingerprint(request));
    const std::string path = stem + ".pt";
    if (fs::exists(path, ec)) {
        auto loaded = VisuomotorPolicy::load(path);
        if (loaded) return CachedPolicy{std::move(loaded).value(), path, false};
        // A damaged cache entry is trained again, never trusted.
        fs::remove(path, ec);
    }
    const std::string data = stem + ".zarr";
    auto written =
        sim::write_demonstrations_zarr(request.demonstrations, data, request.camera_width, request.camera_height);
    if (!written) return written.error();
    if (*written == 0) return Error{fmt::format("{}: no successful demonstration to train on", request.task)};
    auto buffer = zarr::read_replay_buffer(data);
    if (!buffer) return buffer.error();
    auto model = VisuomotorPolicy::create(request.shape, normalisation_of(*buffer), request.training.seed);
    if (!model) return model.error();
    auto report = train(*model, *buffer, request.training);
    if (!report) return report.error();
    model->set_metadata(training_metadata(request.task, "v1", data, *buffer, *report, request.training, nullptr));
    if (auto saved = model->save(path); !saved) return saved.error();
    return CachedPolicy{std::move(model).value(), path, true};
}

Result<CachedPolicy> scripted_task_policy(const ScriptedPolicyRequest& request) {
    auto task = sim::parse_task(request.task);
    if (!task) return task.error();
    if (request.demonstrations < 1) return Error{"policy demonstrations: at least 1"};
    PolicyRequest r;
    r.task = request.task;
    r.training = request.training;
    r.cache_dir = request.cache_dir;
    const sim::Encoder encoder(64);  // unused by training; the records carry its embeddings
    for (int n = 1; n <= request.demonstrations; ++n) {
        auto record = sim::run_expert_episode(*task, static_cast<std::uint32_t>(n), encoder,
                                              sim::default_max_steps(*task), request.engine);
        if (record.success) r.demonstrations.push_back(std::move(record));
        if (request.recording_progress) request.recording_progress(n, request.demonstrations);
    }
    return cached_policy(r);
}

Result<std::vector<std::vector<float>>> embed_steps(const VisuomotorPolicy& policy, const sim::EpisodeRecord& record,
                                                    int camera_width, int camera_height) {
    const auto states = sim::replay(record);
    std::vector<std::vector<float>> out;
    for (std::size_t t = 1; t < states.size(); ++t) {
        const auto images = sim::render(states[t], camera_width, camera_height);
        auto latent = policy.encode({images.side, images.wrist, proprio_of(states[t])});
        if (!latent)
            return Error{fmt::format("episode of seed {}, step {}: {}", record.seed, t, latent.error().message)};
        out.push_back(std::move(latent).value());
    }
    return out;
}

}  // namespace armada::policy
