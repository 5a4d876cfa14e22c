#pragma once

// One serialized sample (as a recording keeps it: CDR with its encapsulation
// header) decoded into its armada type, without a participant.

#include <cstdint>
#include <cstring>

#include "armada/dds/topics.hpp"

namespace armada::dds {

// False when the bytes are not a T (fastcdr throws on a payload that ends early).
template <class T>
bool decode_cdr(const std::uint8_t* data, std::size_t size, T& out) {
    typename TopicTraits<T>::PubSubType type;
    eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
    std::memcpy(payload.data, data, size);
    payload.length = static_cast<std::uint32_t>(size);
    try {
        return type.deserialize(&payload, &out);
    } catch (...) {
        return false;
    }
}

}  // namespace armada::dds
