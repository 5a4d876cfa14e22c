#include "plugin_backend.hpp"

#include <dlfcn.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <array>
#include <optional>

namespace armada::robot {

namespace {

using AbiFunction = const char* (*)();
using CreateFunction = RobotBackend* (*)(const PluginContext*, char*, std::size_t);
using DestroyFunction = void (*)(RobotBackend*);

class PluginBackend final : public RobotBackend {
public:
    PluginBackend(void* library, std::string path, RobotBackend* backend, DestroyFunction destroy)
        : library_(library), path_(std::move(path)), backend_(backend), destroy_(destroy) {}
    ~PluginBackend() override {
        destroy_(backend_);
        dlclose(library_);
    }
    PluginBackend(const PluginBackend&) = delete;
    PluginBackend& operator=(const PluginBackend&) = delete;

    std::string name() const override {
        return guarded("name", std::string("plugin"), [&] { return backend_->name(); });
    }
    // A call that throws gives the last good answer, and no move goes out
    // until state() answers again: the node must not steer from a pose it
    // does not have (the first one may be a made-up origin).
    ArmState state() const override {
        const auto why = threw([&] { last_state_ = backend_->state(); });
        log_if_threw("state", why);
        state_unknown_ = why.has_value();
        return last_state_;
    }
    ArmLimits limits() const override {
        last_limits_ = guarded("limits", last_limits_, [&] { return backend_->limits(); });
        return last_limits_;
    }
    std::optional<double> step_duration_s() const override {
        return guarded("step_duration_s", std::optional<double>{}, [&] { return backend_->step_duration_s(); });
    }
    Result<void> move(const MotionCommand& command) override {
        if (state_unknown_) {
            return Error{fmt::format("backend plugin {}: not moving while state() fails", path_)};
        }
        return guarded_result("move", [&] { return backend_->move(command); });
    }
    Result<CameraFrames> capture() override {
        return guarded_result("capture", [&] { return backend_->capture(); });
    }
    Result<void> start_episode(std::uint32_t episode) override {
        return guarded_result("start_episode", [&] { return backend_->start_episode(episode); });
    }
    void mark_step(int step) override {
        log_if_threw("mark_step", threw([&] { backend_->mark_step(step); }));
    }
    void scene_reset(int step) override {
        log_if_threw("scene_reset", threw([&] { backend_->scene_reset(step); }));
    }
    std::optional<bool> task_done() const override {
        return guarded("task_done", std::optional<bool>{}, [&] { return backend_->task_done(); });
    }
    nlohmann::json ground_truth() const override {
        return guarded("ground_truth", nlohmann::json(nullptr), [&] { return backend_->ground_truth(); });
    }
    std::vector<double> scene_features() const override {
        return guarded("scene_features", std::vector<double>{}, [&] { return backend_->scene_features(); });
    }

private:
    // What f threw, if it did.
    template <class F>
    static std::optional<std::string> threw(F&& f) {
        try {
            f();
            return std::nullopt;
        } catch (const std::exception& e) {
            return std::string(e.what());
        } catch (...) {
            return std::string("something that is not a std::exception");
        }
    }
    void log_if_threw(const char* call, const std::optional<std::string>& why) const {
        if (why) spdlog::error("backend plugin {}: {}() threw: {}", path_, call, *why);
    }
    template <class T, class F>
    T guarded(const char* call, T fallback, F&& f) const {
        T result = std::move(fallback);
        log_if_threw(call, threw([&] { result = f(); }));
        return result;
    }
    template <class F>
    auto guarded_result(const char* call, F&& f) const -> decltype(f()) {
        std::optional<decltype(f())> result;
        if (auto why = threw([&] { result.emplace(f()); })) {
            return Error{fmt::format("backend plugin {}: {}() threw: {}", path_, call, *why)};
        }
        return std::move(*result);
    }

    void* library_;
    std::string path_;
    mutable ArmState last_state_;
    mutable bool state_unknown_ = false;  // the last state() threw
    mutable ArmLimits last_limits_;
    RobotBackend* backend_;
    DestroyFunction destroy_;
};

}  // namespace

Result<std::unique_ptr<RobotBackend>> load_backend_plugin(const std::string& path, const PluginContext& context) {
    // RTLD_LOCAL: two plugins' symbols never mix; RTLD_NOW: a missing symbol fails here, not mid-episode.
    void* library = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (library == nullptr) {
        return Error{fmt::format("plugin.path: cannot load {}: {}", path, dlerror())};
    }
    const auto fail = [&](std::string why) -> Result<std::unique_ptr<RobotBackend>> {
        dlclose(library);
        return Error{fmt::format("plugin.path: {}: {}", path, why)};
    };
    const auto abi = reinterpret_cast<AbiFunction>(dlsym(library, "armada_backend_plugin_abi"));
    const auto create = reinterpret_cast<CreateFunction>(dlsym(library, "armada_backend_plugin_create"));
    const auto destroy = reinterpret_cast<DestroyFunction>(dlsym(library, "armada_backend_plugin_destroy"));
    if (abi == nullptr || create == nullptr || destroy == nullptr) {
        return fail(
            "not an armada backend plugin (no armada_backend_plugin_abi, _create and _destroy; "
            "see ARMADA_BACKEND_PLUGIN in armada/robot/backend_plugin.hpp)");
    }
    if (const std::string stamp = abi(); stamp != ARMADA_BACKEND_PLUGIN_ABI) {
        return fail(fmt::format("built for ABI {}, this node is {}: rebuild the plugin against this armada", stamp,
                                ARMADA_BACKEND_PLUGIN_ABI));
    }
    std::array<char, 1024> error{};
    RobotBackend* backend = create(&context, error.data(), error.size());
    if (backend == nullptr) {
        return fail(
            fmt::format("the plugin refused to start: {}", error[0] != '\0' ? error.data() : "(no reason given)"));
    }
    spdlog::info("robot '{}': backend plugin {} loaded", context.robot_id, path);
    return std::unique_ptr<RobotBackend>(std::make_unique<PluginBackend>(library, path, backend, destroy));
}

}  // namespace armada::robot
