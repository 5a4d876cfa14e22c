#include "renderer.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <fmt/format.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>

namespace armada::sim::mujoco {

namespace {

// Models rendered recently keep their GL resources: a process renders a few
// robots' scenes in turn, and a new episode's model replaces the oldest.
constexpr std::size_t cached_models = 8;

// The largest frame armada renders (the offscreen buffer is allocated at this size).
constexpr int largest_frame = 256;

std::string egl_error(const char* step) {
    return fmt::format(
        "offscreen rendering unavailable: {} failed (EGL error 0x{:x}); install libegl-mesa0 and "
        "libgl1-mesa-dri (deploy/install-deps.sh)",
        step, static_cast<unsigned>(eglGetError()));
}

}  // namespace

struct Renderer::Context {
    std::weak_ptr<const PhysicsModel> owner;
    const PhysicsModel* key = nullptr;
    mjModel* model = nullptr;  // a copy: the offscreen size and samples are set for armada's frames
    mjData* data = nullptr;
    mjvScene scene;
    mjvOption option;
    mjrContext render;

    ~Context() {
        mjr_freeContext(&render);
        mjv_freeScene(&scene);
        mj_deleteData(data);
        mj_deleteModel(model);
    }
};

Result<Renderer*> Renderer::for_this_thread() {
    thread_local std::unique_ptr<Renderer> renderer;
    thread_local std::string failure;
    if (renderer) {
        return renderer.get();
    }
    if (!failure.empty()) {
        return Error{failure};
    }
    auto made = std::unique_ptr<Renderer>(new Renderer());
    const auto fail = [&](const char* step) -> Result<Renderer*> {
        failure = egl_error(step);
        return Error{failure};
    };
    EGLDisplay display = EGL_NO_DISPLAY;
    // Mesa's surfaceless platform needs neither X nor a GPU device.
    const auto platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (platform_display != nullptr) {
        display = platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    }
    if (display == EGL_NO_DISPLAY) {
        display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    }
    EGLint major = 0;
    EGLint minor = 0;
    if (display == EGL_NO_DISPLAY || eglInitialize(display, &major, &minor) != EGL_TRUE) {
        return fail("eglInitialize");
    }
    made->display_ = display;
    const EGLint attributes[] = {EGL_RED_SIZE,
                                 8,
                                 EGL_GREEN_SIZE,
                                 8,
                                 EGL_BLUE_SIZE,
                                 8,
                                 EGL_ALPHA_SIZE,
                                 8,
                                 EGL_DEPTH_SIZE,
                                 24,
                                 EGL_STENCIL_SIZE,
                                 8,
                                 EGL_COLOR_BUFFER_TYPE,
                                 EGL_RGB_BUFFER,
                                 EGL_SURFACE_TYPE,
                                 EGL_PBUFFER_BIT,
                                 EGL_RENDERABLE_TYPE,
                                 EGL_OPENGL_BIT,
                                 EGL_NONE};
    EGLConfig config = nullptr;
    EGLint configs = 0;
    if (eglChooseConfig(display, attributes, &config, 1, &configs) != EGL_TRUE || configs < 1) {
        return fail("eglChooseConfig");
    }
    if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) {
        return fail("eglBindAPI(OpenGL)");
    }
    EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr);
    if (context == EGL_NO_CONTEXT) {
        return fail("eglCreateContext");
    }
    made->egl_context_ = context;
    if (eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context) != EGL_TRUE) {
        return fail("eglMakeCurrent");
    }
    renderer = std::move(made);
    return renderer.get();
}

Renderer::~Renderer() {
    contexts_.clear();  // their GL objects go while the context is still current
    if (egl_context_ != nullptr) {
        eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(display_, egl_context_);
    }
    // The display stays initialised: it is the process's, other threads render on it.
}

Renderer::Context* Renderer::context_for(const std::shared_ptr<const PhysicsModel>& model) {
    std::erase_if(contexts_, [](const auto& c) { return c->owner.expired(); });
    for (auto it = contexts_.begin(); it != contexts_.end(); ++it) {
        if ((*it)->key == model.get()) {
            std::rotate(it, it + 1, contexts_.end());
            return contexts_.back().get();
        }
    }
    if (contexts_.size() >= cached_models) {
        contexts_.erase(contexts_.begin());
    }
    auto context = std::make_unique<Context>();
    context->owner = model;
    context->key = model.get();
    context->model = mj_copyModel(nullptr, model->model());
    context->model->vis.global.offwidth = largest_frame;
    context->model->vis.global.offheight = largest_frame;
    context->data = mj_makeData(context->model);
    mjv_defaultScene(&context->scene);
    mjv_defaultOption(&context->option);
    mjr_defaultContext(&context->render);
    mjv_makeScene(context->model, &context->scene, 500);
    mjr_makeContext(context->model, &context->render, mjFONTSCALE_50);
    contexts_.push_back(std::move(context));
    return contexts_.back().get();
}

Result<cv::Mat> Renderer::render(const std::shared_ptr<const PhysicsModel>& model, const std::vector<double>& state,
                                 int camera, const Lighting& lighting, int width, int height) {
    if (width < 1 || height < 1 || width > largest_frame || height > largest_frame) {
        return Error{fmt::format("camera frames are 1..{} pixels a side, not {}x{}", largest_frame, width, height)};
    }
    if (static_cast<int>(state.size()) != model->state_size()) {
        return Error{
            fmt::format("a physics state of {} values for a scene that needs {}", state.size(), model->state_size())};
    }
    Context* context = context_for(model);
    const mjModel* m = context->model;
    mjData* d = context->data;
    std::copy(state.begin() + 1, state.begin() + 1 + m->nq, d->qpos);
    mj_kinematics(m, d);
    mj_camlight(m, d);

    mjvCamera view;
    mjv_defaultCamera(&view);
    view.type = mjCAMERA_FIXED;
    view.fixedcamid = camera;
    mjv_updateScene(m, d, &context->option, nullptr, &view, mjCAT_ALL, &context->scene);
    // The episode's lighting (and a lighting-change failure) scales every light.
    const std::array<double, 3> rgb{lighting.tint[2], lighting.tint[1], lighting.tint[0]};
    for (int l = 0; l < context->scene.nlight; ++l) {
        for (int c = 0; c < 3; ++c) {
            const auto scale = static_cast<float>(lighting.brightness * rgb[static_cast<std::size_t>(c)]);
            context->scene.lights[l].diffuse[c] *= scale;
            context->scene.lights[l].ambient[c] *= scale;
        }
    }
    const mjrRect viewport{0, 0, width, height};
    // mjr_render draws into whichever framebuffer is bound: bind this model's.
    mjr_setBuffer(mjFB_OFFSCREEN, &context->render);
    mjr_render(viewport, &context->scene, &context->render);
    // GL packs rows to 4 bytes.
    const std::size_t stride = (static_cast<std::size_t>(width) * 3 + 3) / 4 * 4;
    std::vector<unsigned char> pixels(stride * static_cast<std::size_t>(height));
    mjr_readPixels(pixels.data(), nullptr, viewport, &context->render);
    const cv::Mat rgb_image(height, width, CV_8UC3, pixels.data(), stride);
    cv::Mat image;
    cv::flip(rgb_image, image, 0);  // OpenGL's rows run bottom-up
    cv::cvtColor(image, image, cv::COLOR_RGB2BGR);
    return image;
}

}  // namespace armada::sim::mujoco
