#pragma once

// Camera frames as they travel (CompressedImage: JPEG or PNG) and as the code
// holds them (cv::Mat, CV_8UC3 BGR).

#include <armada/msg/perception.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <string_view>
#include <vector>

#include "armada/common/result.hpp"

namespace armada::messages {

// The decoded frame; an error naming `what` (e.g. "camera_frames.side_cam")
// when its format is neither jpeg nor png, the bytes do not decode, or the
// picture's size is not the width and height it claims.
Result<cv::Mat> decode_image(const msg::CompressedImage& image, std::string_view what);

// `jpeg_quality` 1-100; 0: lossless PNG.
msg::CompressedImage encode_image(const cv::Mat& bgr, int jpeg_quality);

// The message of a frame already coded: `bytes` in `format` ("jpeg" or "png"), of `image`'s size.
msg::CompressedImage image_message(const cv::Mat& image, const std::vector<std::uint8_t>& bytes,
                                   std::string_view format);

}  // namespace armada::messages
