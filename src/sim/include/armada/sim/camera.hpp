#pragma once

// The robot's two cameras, drawn with OpenCV (side view and a wrist view
// looking down from the gripper), and the policy encoder: a fixed random
// projection of both downsampled images plus proprioception. Deterministic:
// equal scenes give equal pixels and equal embeddings.

#include <opencv2/core.hpp>

#include <vector>

#include "armada/sim/world.hpp"

namespace armada::sim {

struct CameraImages {
    cv::Mat side;   // CV_8UC3, BGR
    cv::Mat wrist;  // CV_8UC3, BGR
};

CameraImages render(const SceneState& state, int width = 96, int height = 96);

class Encoder {
public:
    explicit Encoder(int dimension = 64, unsigned seed = 20261213);
    std::vector<float> encode(const CameraImages& images, const SceneState& state) const;
    int dimension() const { return dimension_; }

private:
    int dimension_;
    cv::Mat projection_;  // dimension x inputs, CV_32F
};

}  // namespace armada::sim
