// A real policy's encoder drops in through OpenCV's dnn module: a tiny ONNX
// model made by make_tiny_encoder.py (python3-onnx) gives exactly
// tanh(x W) for the documented input layout.

#include <catch2/catch.hpp>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <fstream>

#include "armada/float_core/npy.hpp"
#include "armada/sim/camera.hpp"

namespace {

namespace sim = armada::sim;

// The documented contract, written out independently: NCHW, side then wrist, BGR, [-0.5, 0.5].
std::vector<double> contract_input(const sim::CameraImages& images) {
    std::vector<double> x;
    for (const cv::Mat* image : {&images.side, &images.wrist}) {
        cv::Mat small;
        cv::resize(*image, small, cv::Size(16, 16), 0, 0, cv::INTER_AREA);
        for (int ch = 0; ch < 3; ++ch) {
            for (int r = 0; r < 16; ++r) {
                for (int c = 0; c < 16; ++c) {
                    x.push_back(small.at<cv::Vec3b>(r, c)[ch] / 255.0 - 0.5);
                }
            }
        }
    }
    return x;
}

}  // namespace

TEST_CASE("an ONNX encoder computes the model's output on the documented input layout") {
    const std::string dir = ARMADA_ONNX_ENCODER_DIR;
    auto encoder = sim::Encoder::from_onnx(dir + "/encoder.onnx");
    REQUIRE(encoder.ok());
    CHECK(encoder->dimension() == 32);
    auto weights = armada::float_core::read_npy(dir + "/W.npy");
    REQUIRE(weights.ok());
    REQUIRE(weights->rows() == 6 * 16 * 16);

    sim::World world(sim::Task::pick_place, 12);
    const auto images = sim::render(world.state());
    const auto embedding = encoder->encode(images, world.state());
    REQUIRE(embedding.size() == 32);
    const auto x = contract_input(images);
    for (int k = 0; k < 32; ++k) {
        double projected = 0.0;
        for (std::size_t i = 0; i < x.size(); ++i) {
            projected += x[i] * (*weights)(static_cast<Eigen::Index>(i), k);
        }
        CHECK(static_cast<double>(embedding[static_cast<std::size_t>(k)]) == Approx(std::tanh(projected)).margin(1e-5));
    }
    CHECK(encoder->encode(images, world.state()) == embedding);
}

TEST_CASE("a file that is not an ONNX model is refused, naming it") {
    const std::string path = std::string(ARMADA_ONNX_ENCODER_DIR) + "/not_a_model.onnx";
    std::ofstream(path) << "hello";
    auto encoder = sim::Encoder::from_onnx(path);
    REQUIRE_FALSE(encoder.ok());
    CHECK_THAT(encoder.error().message, Catch::StartsWith(path + ": cannot load the ONNX encoder"));
}
