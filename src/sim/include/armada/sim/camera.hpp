#pragma once

// The robot's two cameras, drawn with OpenCV (side view and a wrist view
// looking down from the gripper), and the policy encoder: a fixed random
// projection of both downsampled images plus proprioception. Deterministic:
// equal scenes give equal pixels and equal embeddings.

#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/sim/world.hpp"

namespace armada::sim {

struct CameraImages {
    cv::Mat side;   // CV_8UC3, BGR
    cv::Mat wrist;  // CV_8UC3, BGR
};

// The mujoco engine's frames come from MuJoCo's renderer (offscreen EGL);
// a machine that cannot render throws std::runtime_error saying why.
CameraImages render(const SceneState& state, int width = 96, int height = 96);

// The policy encoder. By default a fixed random projection; from_onnx() runs a
// real policy's encoder instead (OpenCV's dnn module). ONNX contract: one
// float input, NCHW [1, 6, S, S]: the side then the wrist image, BGR, each
// resized to S x S and scaled to [-0.5, 0.5]; the output, flattened, is the
// embedding.
class Encoder {
public:
    explicit Encoder(int dimension = 64, unsigned seed = 20261213);
    static Result<Encoder> from_onnx(const std::string& path, int input_size = 16);

    std::vector<float> encode(const CameraImages& images, const SceneState& state) const;
    int dimension() const { return dimension_; }

private:
    struct OnnxTag {};
    explicit Encoder(OnnxTag) {}

    int dimension_ = 0;
    cv::Mat projection_;  // random features: dimension x inputs, CV_32F
    struct Onnx;
    std::shared_ptr<Onnx> onnx_;  // set when running an ONNX model
};

}  // namespace armada::sim
