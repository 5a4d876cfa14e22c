#pragma once

// Hand-built recordings: armada messages serialized as Fast DDS sends them
// and written to MCAP the way `armada record` does (one channel per topic,
// cdr, the type name as schema name), at the log times a test chooses.

#include <cstring>
#include <map>
#include <string>

#include "armada/dds/topics.hpp"
#include "armada/mcap/mcap.hpp"
#include "armada/messages/schemas.hpp"

namespace armada::test {

template <class T>
std::vector<std::uint8_t> serialize(const T& sample) {
    typename dds::TopicTraits<T>::PubSubType type;
    auto* data = const_cast<T*>(&sample);
    eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(data)());
    if (!type.serialize(data, &payload)) {
        return {};
    }
    return {payload.data, payload.data + payload.length};
}

class RecordingBuilder {
public:
    explicit RecordingBuilder(std::string path, mcap::WriterOptions options = {})
        : writer_(std::move(mcap::Writer::open(path, options)).value()) {}

    template <class T>
    void add(const T& sample, std::uint64_t log_time) {
        add_bytes<T>(serialize(sample), log_time);
    }

    // Bytes as they are, on T's channel (a hostile or broken sample).
    template <class T>
    void add_bytes(const std::vector<std::uint8_t>& bytes, std::uint64_t log_time) {
        const std::string topic(dds::TopicTraits<T>::name);
        auto channel = channels_.find(topic);
        if (channel == channels_.end()) {
            typename dds::TopicTraits<T>::PubSubType type;
            const std::string text = schema_.empty() ? armada::messages::schema_text(type.getName()) : schema_;
            const auto schema = writer_.add_schema(type.getName(), "omgidl", text).value();
            channel = channels_.emplace(topic, writer_.add_channel(topic, schema, "cdr").value()).first;
        }
        (void)writer_.write(channel->second, sequence_++, log_time, log_time, bytes.data(), bytes.size());
    }

    // The schema text of channels opened from now on (a recording of another IDL); empty: this build's.
    void use_schema(std::string text) { schema_ = std::move(text); }

    void close() { (void)writer_.close(); }

private:
    mcap::Writer writer_;
    std::map<std::string, std::uint16_t> channels_;
    std::uint32_t sequence_ = 0;
    std::string schema_;
};

}  // namespace armada::test
