#pragma once

// MuJoCo's renderer without a display: an EGL context on Mesa's software
// rasteriser (surfaceless platform, no window, no GPU), one per thread,
// made current on the thread that renders. Each scene model gets its
// render context (textures, meshes, the offscreen framebuffer) on first use.

#include <opencv2/core.hpp>

#include <memory>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/sim/world.hpp"
#include "physics.hpp"

namespace armada::sim::mujoco {

class Renderer {
public:
    // This thread's renderer; an Error naming the EGL step that failed when
    // the machine cannot render (no libEGL, no Mesa driver).
    static Result<Renderer*> for_this_thread();

    // The camera `camera` of `model` in the physics `state` (PhysicsData::state()),
    // lit as `lighting` says; BGR, CV_8UC3, width x height.
    Result<cv::Mat> render(const std::shared_ptr<const PhysicsModel>& model, const std::vector<double>& state,
                           int camera, const Lighting& lighting, int width, int height);

    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

private:
    Renderer() = default;
    struct Context;
    Context* context_for(const std::shared_ptr<const PhysicsModel>& model);

    void* display_ = nullptr;  // EGLDisplay
    void* egl_context_ = nullptr;
    std::vector<std::unique_ptr<Context>> contexts_;  // most recently used last
};

}  // namespace armada::sim::mujoco
