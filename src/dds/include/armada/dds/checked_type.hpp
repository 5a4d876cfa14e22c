#pragma once

// Type support that refuses hostile samples before the application sees them:
// a payload larger than the type's bounded maximum, one that does not decode,
// or one whose sequences exceed their IDL bounds. fastcdr bounds primitive
// sequences by the payload size, so no decoded sample allocates more than
// the payload it came in.

#include <atomic>
#include <cstdint>
#include <string_view>

#include "armada/dds/topics.hpp"

namespace armada::dds {

// A description of the violated bound, or nullptr when the sample is within bounds.
inline const char* bounds_violation(const msg::Observation& sample) {
    if (sample.side_cam().data().size() > msg::IMAGE_BYTES_MAX) return "side_cam.data too long";
    if (sample.wrist_cam().data().size() > msg::IMAGE_BYTES_MAX) return "wrist_cam.data too long";
    return nullptr;
}
inline const char* bounds_violation(const msg::RewindReference& sample) {
    if (sample.side_cam().data().size() > msg::IMAGE_BYTES_MAX) return "side_cam.data too long";
    if (sample.wrist_cam().data().size() > msg::IMAGE_BYTES_MAX) return "wrist_cam.data too long";
    return nullptr;
}
inline const char* bounds_violation(const msg::CameraFrames& sample) {
    if (sample.side_cam().data().size() > msg::IMAGE_BYTES_MAX) return "side_cam.data too long";
    if (sample.wrist_cam().data().size() > msg::IMAGE_BYTES_MAX) return "wrist_cam.data too long";
    return nullptr;
}
inline const char* bounds_violation(const msg::SimState& sample) {
    return sample.object_count() > sample.objects().size() ? "object_count above 8" : nullptr;
}
inline const char* bounds_violation(const msg::PolicyEmbedding& sample) {
    return sample.embedding().size() > msg::EMBEDDING_DIM_MAX ? "embedding too long" : nullptr;
}
inline const char* bounds_violation(const msg::OperatorStatus& sample) {
    return sample.task_count() > msg::OPERATOR_TASKS_MAX ? "task_count above OPERATOR_TASKS_MAX" : nullptr;
}
template <class T>
const char* bounds_violation(const T&) {
    return nullptr;
}

// Counts and logs (first and every 1000th) rejected samples of one topic.
void report_rejected_sample(std::string_view topic, const char* reason, std::uint64_t count);

template <class T>
class CheckedPubSubType : public TopicTraits<T>::PubSubType {
    using Base = typename TopicTraits<T>::PubSubType;

public:
    bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
        const char* reason = nullptr;
        if (payload->length > this->m_typeSize) {
            reason = "payload larger than the type's maximum serialized size";
        } else if (!Base::deserialize(payload, data)) {
            reason = "payload does not decode as this type";
        } else {
            reason = bounds_violation(*static_cast<const T*>(data));
        }
        if (reason == nullptr) {
            return true;
        }
        report_rejected_sample(TopicTraits<T>::name, reason, ++rejected_);
        return false;
    }

    std::uint64_t rejected() const { return rejected_.load(); }

private:
    std::atomic<std::uint64_t> rejected_{0};
};

}  // namespace armada::dds
