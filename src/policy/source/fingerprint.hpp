#pragma once

// Internal: FNV-1a over bytes, for keys that say "the same input": the
// learned policy's latent cache and the trained-policy cache.

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

namespace armada::policy {

class Fingerprint {
public:
    void add(const void* data, std::size_t size) {
        const auto* bytes = static_cast<const std::uint8_t*>(data);
        for (std::size_t k = 0; k < size; ++k) hash_ = (hash_ ^ bytes[k]) * 1099511628211ULL;
    }
    template <class T>
    void add(const T& value) {
        add(&value, sizeof(value));
    }
    void add(const std::string& text) { add(text.data(), text.size()); }
    void add(const cv::Mat& image) {
        const cv::Mat continuous = image.isContinuous() ? image : image.clone();
        add(continuous.data, continuous.total() * continuous.elemSize());
    }
    std::uint64_t value() const { return hash_; }

private:
    std::uint64_t hash_ = 1469598103934665603ULL;
};

}  // namespace armada::policy
