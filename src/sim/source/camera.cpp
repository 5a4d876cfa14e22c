#include "armada/sim/camera.hpp"

#include <fmt/format.h>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "mujoco/renderer.hpp"

namespace armada::sim {

namespace {

constexpr int encoder_side = 16;  // images downsampled to 16 x 16 before projection
constexpr int proprio_inputs = 4;

cv::Scalar lit(const std::array<double, 3>& bgr, const Lighting& light, double shade = 1.0) {
    return cv::Scalar(255.0 * std::clamp(bgr[0] * light.brightness * light.tint[0] * shade, 0.0, 1.0),
                      255.0 * std::clamp(bgr[1] * light.brightness * light.tint[1] * shade, 0.0, 1.0),
                      255.0 * std::clamp(bgr[2] * light.brightness * light.tint[2] * shade, 0.0, 1.0));
}

// The table's wood grain: seeded per episode, so textures vary between episodes.
void draw_table_texture(cv::Mat& image, const cv::Rect& area, std::uint32_t seed, const Lighting& light) {
    cv::RNG rng(seed);
    for (int k = 0; k < 12; ++k) {
        const int y = area.y + rng.uniform(0, std::max(1, area.height));
        const double shade = 0.85 + 0.1 * rng.uniform(0.0, 1.0);
        cv::line(image, {area.x, y}, {area.x + area.width, y + rng.uniform(-3, 4)},
                 lit({0.45, 0.55, 0.65}, light, shade), 1);
    }
}

CameraImages draw(const SceneState& state, int width, int height) {
    const Lighting& light = state.lighting;
    CameraImages images;

    // Side camera: in front of the table, looking across it (+y) and down, so
    // an object's x and y (depth) and the gripper's height all show; the
    // gripper casts a shadow on the table below it.
    cv::Mat side(height, width, CV_8UC3, lit({0.75, 0.75, 0.72}, light));
    const auto to_side = [&](double x, double y, double z) {
        return cv::Point(static_cast<int>((x + 0.45) / 0.9 * width),
                         static_cast<int>(height * (0.70 - 0.714 * y - 0.9 * z)));
    };
    const int far_edge = to_side(0.0, 0.5, 0.0).y;
    cv::rectangle(side, cv::Rect(0, far_edge, width, height - far_edge), lit({0.5, 0.6, 0.7}, light), cv::FILLED);
    draw_table_texture(side, cv::Rect(0, far_edge, width, height - far_edge), state.texture_seed, light);
    std::vector<std::size_t> order(state.objects.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        // The flat goal mat first (everything stands on it), then far before near.
        const bool goal_a = state.objects[a].kind == ObjectKind::goal,
                   goal_b = state.objects[b].kind == ObjectKind::goal;
        if (goal_a != goal_b) return goal_a;
        return state.objects[a].position.y() > state.objects[b].position.y();
    });
    const cv::Point shadow = to_side(state.ee.x(), state.ee.y(), 0.0);
    const int shadow_radius = std::max(2, static_cast<int>(0.03 / 0.9 * width));
    cv::ellipse(side, shadow, cv::Size(shadow_radius, std::max(1, shadow_radius / 2)), 0, 0, 360,
                lit({0.3, 0.35, 0.4}, light), cv::FILLED);
    for (std::size_t k : order) {
        const auto& object = state.objects[k];
        if (object.position.z() < -0.1) continue;  // fallen off the table
        const double w = object.upright ? object.size.x() : object.size.z();
        const double h = object.upright ? object.size.z() : object.size.x();
        const double d = object.size.y();
        const Vec3& p = object.position;
        // The front face (shaded), then the top face (lit) seen from above the front.
        const cv::Point front_top_left = to_side(p.x() - w / 2.0, p.y() - d / 2.0, p.z() + h / 2.0);
        const cv::Point front_bottom_right = to_side(p.x() + w / 2.0, p.y() - d / 2.0, p.z() - h / 2.0);
        const cv::Point back_top_left = to_side(p.x() - w / 2.0, p.y() + d / 2.0, p.z() + h / 2.0);
        const cv::Rect front(front_top_left, front_bottom_right);
        const cv::Rect top(back_top_left, cv::Point(front_bottom_right.x, front_top_left.y));
        if (object.kind == ObjectKind::bin) {
            cv::rectangle(side, top, lit(object.color, light), 2);
            cv::rectangle(side, front, lit(object.color, light, 0.7), 2);
        } else if (object.kind == ObjectKind::goal) {
            cv::ellipse(side, (top.tl() + top.br()) / 2,
                        cv::Size(std::max(1, top.width / 2), std::max(1, top.height / 2)), 0, 0, 360,
                        lit(object.color, light), cv::FILLED);
        } else {
            cv::rectangle(side, front, lit(object.color, light, 0.7), cv::FILLED);
            cv::rectangle(side, top, lit(object.color, light), cv::FILLED);
        }
    }
    const cv::Point wrist = to_side(state.ee.x(), state.ee.y(), state.ee.z());
    const int opening = static_cast<int>(2 + 5 * (1.0 - state.gripper));
    cv::line(side, to_side(state.ee.x() - 0.1, state.ee.y() + 0.1, 0.6), {wrist.x, wrist.y - 6},
             lit({0.3, 0.3, 0.3}, light), 2);
    cv::line(side, {wrist.x - opening, wrist.y - 6}, {wrist.x - opening, wrist.y}, lit({0.1, 0.1, 0.1}, light), 2);
    cv::line(side, {wrist.x + opening, wrist.y - 6}, {wrist.x + opening, wrist.y}, lit({0.1, 0.1, 0.1}, light), 2);
    images.side = side;

    // Wrist camera: looking down from the end effector; the view widens with height.
    cv::Mat top(height, width, CV_8UC3, lit({0.5, 0.6, 0.7}, light));
    draw_table_texture(top, cv::Rect(0, 0, width, height), state.texture_seed ^ 0x9e3779b9U, light);
    const double half_view = 0.06 + 0.6 * state.ee.z();
    const auto to_top = [&](double x, double y) {
        return cv::Point2f(static_cast<float>((x - state.ee.x() + half_view) / (2 * half_view) * width),
                           static_cast<float>((state.ee.y() - y + half_view) / (2 * half_view) * height));
    };
    const double pixels_per_metre = width / (2 * half_view);
    std::vector<std::size_t> flat_first(state.objects.size());
    for (std::size_t k = 0; k < flat_first.size(); ++k) flat_first[k] = k;
    std::stable_partition(flat_first.begin(), flat_first.end(),
                          [&](std::size_t k) { return state.objects[k].kind == ObjectKind::goal; });
    for (std::size_t k : flat_first) {
        const auto& object = state.objects[k];
        if (object.position.z() < -0.1) continue;
        const cv::Point2f centre = to_top(object.position.x(), object.position.y());
        const double height_gain = 1.0 + 0.5 * object.position.z() / std::max(0.05, state.ee.z());
        if (object.kind == ObjectKind::puck || object.kind == ObjectKind::goal) {
            const int radius = std::max(1, static_cast<int>(object.size.x() / 2 * pixels_per_metre));
            cv::circle(top, centre, radius, lit(object.color, light), cv::FILLED);
            continue;
        }
        const double length = object.upright ? object.size.x() : object.size.z();
        const cv::RotatedRect box(centre,
                                  cv::Size2f(static_cast<float>(length * pixels_per_metre * height_gain),
                                             static_cast<float>(object.size.y() * pixels_per_metre * height_gain)),
                                  static_cast<float>(-object.yaw * 180.0 / M_PI));
        cv::Point2f corners[4];
        box.points(corners);
        std::vector<cv::Point> polygon(corners, corners + 4);
        if (object.kind == ObjectKind::bin) {
            cv::polylines(top, polygon, true, lit(object.color, light), 3);
        } else {
            cv::fillConvexPoly(top, polygon, lit(object.color, light));
        }
    }
    const int gap = static_cast<int>(4 + 10 * (1.0 - state.gripper));
    cv::rectangle(top, cv::Rect(width / 2 - gap - 3, height - 14, 3, 14), lit({0.15, 0.15, 0.15}, light), cv::FILLED);
    cv::rectangle(top, cv::Rect(width / 2 + gap, height - 14, 3, 14), lit({0.15, 0.15, 0.15}, light), cv::FILLED);
    images.wrist = top;
    return images;
}

}  // namespace

CameraImages render(const SceneState& state, int width, int height) {
    if (state.engine == Engine::planar) {
        return draw(state, width, height);
    }
    auto renderer = mujoco::Renderer::for_this_thread();
    if (!renderer) {
        throw std::runtime_error(renderer.error().message);
    }
    const auto& model = state.physics.model;
    CameraImages images;
    for (auto [camera, image] :
         {std::pair{model->side_camera(), &images.side}, std::pair{model->wrist_camera(), &images.wrist}}) {
        auto frame = renderer.value()->render(model, state.physics.state, camera, state.lighting, width, height);
        if (!frame) {
            throw std::runtime_error(frame.error().message);
        }
        *image = std::move(frame).value();
    }
    return images;
}

struct Encoder::Onnx {
    cv::dnn::Net net;
    int input_size = 16;
    std::mutex mutex;  // forward() is not const
};

Result<Encoder> Encoder::from_onnx(const std::string& path, int input_size) {
    auto onnx = std::make_shared<Onnx>();
    try {
        onnx->net = cv::dnn::readNetFromONNX(path);
    } catch (const cv::Exception& error) {
        return Error{fmt::format("{}: cannot load the ONNX encoder: {}", path, error.msg)};
    }
    if (onnx->net.empty()) {
        return Error{fmt::format("{}: cannot load the ONNX encoder", path)};
    }
    onnx->input_size = input_size;
    Encoder encoder{OnnxTag{}};
    encoder.onnx_ = onnx;
    // One run on a blank scene tells the embedding size, and proves the model runs.
    const SceneState blank;
    CameraImages images{cv::Mat(96, 96, CV_8UC3, cv::Scalar::all(128)), cv::Mat(96, 96, CV_8UC3, cv::Scalar::all(128))};
    try {
        encoder.dimension_ = static_cast<int>(encoder.encode(images, blank).size());
    } catch (const cv::Exception& error) {
        return Error{fmt::format("{}: the ONNX encoder does not take a [1, 6, {}, {}] input: {}", path, input_size,
                                 input_size, error.msg)};
    }
    return encoder;
}

Encoder::Encoder(int dimension, unsigned seed) : dimension_(dimension) {
    const int inputs = 2 * encoder_side * encoder_side * 3 + proprio_inputs;
    projection_.create(dimension, inputs, CV_32F);
    cv::RNG rng(seed);
    rng.fill(projection_, cv::RNG::NORMAL, 0.0, 1.0 / std::sqrt(static_cast<double>(inputs)));
}

std::vector<float> Encoder::encode(const CameraImages& images, const SceneState& state) const {
    if (onnx_) {
        const int size = onnx_->input_size;
        const int dims[4] = {1, 6, size, size};
        cv::Mat blob(4, dims, CV_32F);
        int channel = 0;
        for (const cv::Mat* image : {&images.side, &images.wrist}) {
            cv::Mat small;
            cv::resize(*image, small, cv::Size(size, size), 0, 0, cv::INTER_AREA);
            for (int ch = 0; ch < 3; ++ch, ++channel) {
                for (int r = 0; r < size; ++r) {
                    for (int c = 0; c < size; ++c) {
                        blob.ptr<float>(0, channel, r)[c] =
                            static_cast<float>(small.at<cv::Vec3b>(r, c)[ch]) / 255.0F - 0.5F;
                    }
                }
            }
        }
        std::lock_guard lock(onnx_->mutex);
        onnx_->net.setInput(blob);
        const cv::Mat output = onnx_->net.forward().reshape(1, 1);
        return std::vector<float>(output.begin<float>(), output.end<float>());
    }
    cv::Mat input(projection_.cols, 1, CV_32F);
    int offset = 0;
    for (const cv::Mat* image : {&images.side, &images.wrist}) {
        cv::Mat small;
        cv::resize(*image, small, cv::Size(encoder_side, encoder_side), 0, 0, cv::INTER_AREA);
        for (int r = 0; r < small.rows; ++r) {
            for (int c = 0; c < small.cols; ++c) {
                const cv::Vec3b pixel = small.at<cv::Vec3b>(r, c);
                for (int ch = 0; ch < 3; ++ch) {
                    // Centred pixels: a constant image component would make every cosine near 1.
                    input.at<float>(offset++) = static_cast<float>(pixel[ch]) / 255.0F - 0.5F;
                }
            }
        }
    }
    input.at<float>(offset++) = static_cast<float>(3.0 * state.ee.x());
    input.at<float>(offset++) = static_cast<float>(3.0 * state.ee.y());
    input.at<float>(offset++) = static_cast<float>(3.0 * state.ee.z());
    input.at<float>(offset++) = static_cast<float>(state.gripper - 0.5);
    const cv::Mat embedding = projection_ * input;
    return std::vector<float>(embedding.begin<float>(), embedding.end<float>());
}

}  // namespace armada::sim
