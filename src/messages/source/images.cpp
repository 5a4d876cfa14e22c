#include "armada/messages/images.hpp"

#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>

#include <vector>

namespace armada::messages {

Result<cv::Mat> decode_image(const msg::CompressedImage& image, std::string_view what) {
    const std::string format = image.format().to_string();
    if (format != "jpeg" && format != "png") {
        return Error{fmt::format("{}: format '{}' is neither jpeg nor png", what, format)};
    }
    if (image.data().empty()) {
        return Error{fmt::format("{}: no image data", what)};
    }
    const cv::Mat bytes(1, static_cast<int>(image.data().size()), CV_8UC1,
                        const_cast<std::uint8_t*>(image.data().data()));
    cv::Mat decoded;
    try {
        decoded = cv::imdecode(bytes, cv::IMREAD_COLOR);
    } catch (const cv::Exception& e) {
        return Error{fmt::format("{}: {} does not decode: {}", what, format, e.what())};
    }
    if (decoded.empty()) {
        return Error{fmt::format("{}: {} data does not decode", what, format)};
    }
    if (decoded.cols != image.width() || decoded.rows != image.height()) {
        return Error{fmt::format("{}: the picture is {}x{}, the message says {}x{}", what, decoded.cols, decoded.rows,
                                 image.width(), image.height())};
    }
    return decoded;
}

msg::CompressedImage encode_image(const cv::Mat& bgr, int jpeg_quality) {
    std::vector<std::uint8_t> bytes;
    if (jpeg_quality > 0) {
        cv::imencode(".jpg", bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality});
    } else {
        cv::imencode(".png", bgr, bytes);
    }
    return image_message(bgr, bytes, jpeg_quality > 0 ? "jpeg" : "png");
}

msg::CompressedImage image_message(const cv::Mat& image, const std::vector<std::uint8_t>& bytes,
                                   std::string_view format) {
    msg::CompressedImage out;
    out.width(static_cast<std::uint16_t>(image.cols));
    out.height(static_cast<std::uint16_t>(image.rows));
    out.format(std::string(format));
    out.data(bytes);
    return out;
}

}  // namespace armada::messages
