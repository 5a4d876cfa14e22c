#pragma once

// A topic's samples as they travel: the serialized CDR, encapsulation header
// included, without decoding it. The recorder subscribes with this type under
// the real type's name and key kind, so it matches every writer.

#include <cstring>
#include <vector>

#include "armada/dds/topics.hpp"

namespace armada::dds {

struct RawSample {
    std::vector<std::uint8_t> bytes;
};

template <class T>
class RawPubSubType final : public eprosima::fastdds::dds::TopicDataType {
    using Inner = typename TopicTraits<T>::PubSubType;
    using Payload = eprosima::fastrtps::rtps::SerializedPayload_t;

public:
    RawPubSubType() {
        setName(inner_.getName());
        m_typeSize = inner_.m_typeSize;
        m_isGetKeyDefined = inner_.m_isGetKeyDefined;
    }

    bool serialize(void* data, Payload* payload) override {
        const auto& bytes = static_cast<RawSample*>(data)->bytes;
        if (bytes.size() > payload->max_size) {
            return false;
        }
        std::memcpy(payload->data, bytes.data(), bytes.size());
        payload->length = static_cast<std::uint32_t>(bytes.size());
        return true;
    }

    bool deserialize(Payload* payload, void* data) override {
        static_cast<RawSample*>(data)->bytes.assign(payload->data, payload->data + payload->length);
        return true;
    }

    std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
        return [data] { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size()); };
    }

    // The key from the decoded sample (writers usually send the key hash, so this is rare).
    bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5) override {
        if (!m_isGetKeyDefined) {
            return false;
        }
        const auto& bytes = static_cast<RawSample*>(data)->bytes;
        Payload payload(static_cast<std::uint32_t>(bytes.size()));
        std::memcpy(payload.data, bytes.data(), bytes.size());
        payload.length = static_cast<std::uint32_t>(bytes.size());
        T sample;
        return inner_.deserialize(&payload, &sample) && inner_.getKey(&sample, handle, force_md5);
    }

    void* createData() override { return new RawSample(); }
    void deleteData(void* data) override { delete static_cast<RawSample*>(data); }

private:
    Inner inner_;
};

}  // namespace armada::dds
