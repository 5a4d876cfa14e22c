#pragma once

// Finding a drawn image (a label, a camera frame) inside a larger one, as
// the screen tests look for what a window shows.

#include <opencv2/imgproc.hpp>

#include <optional>

namespace armada::test {

// Where `image` appears in `screen` (normalised squared difference under 1 %); nullopt if nowhere.
inline std::optional<cv::Point> find_image(const cv::Mat& screen, const cv::Mat& image) {
    cv::Mat score;
    cv::matchTemplate(screen, image, score, cv::TM_SQDIFF_NORMED);
    double best = 1.0;
    cv::Point where;
    cv::minMaxLoc(score, &best, nullptr, &where, nullptr);
    if (best > 0.01) return std::nullopt;
    return where;
}

}  // namespace armada::test
