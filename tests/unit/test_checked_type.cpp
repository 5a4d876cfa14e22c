// Hostile samples are refused at deserialisation: oversized payloads,
// sequences beyond their IDL bound, and length fields that lie.

#include <catch2/catch.hpp>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstring>

#include "armada/dds/checked_type.hpp"
#include "armada/dds/example_samples.hpp"

namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;
namespace msg = armada::msg;

// Serialises with the plain generated type into a payload big enough for anything.
template <class T>
SerializedPayload_t serialize_unchecked(const T& sample, std::uint32_t capacity) {
    typename armada::dds::TopicTraits<T>::PubSubType type;
    SerializedPayload_t payload(capacity);
    // The generated serialize refuses to write past m_typeSize only through the
    // buffer size, so a larger buffer lets us build an over-long sample.
    eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(payload.data), payload.max_size);
    eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
    payload.encapsulation = cdr.endianness() == eprosima::fastcdr::Cdr::BIG_ENDIANNESS ? CDR_BE : CDR_LE;
    cdr.serialize_encapsulation();
    sample.serialize(cdr);
    payload.length = static_cast<std::uint32_t>(cdr.getSerializedDataLength());
    return payload;
}

}  // namespace

TEST_CASE("a valid sample passes the checked type") {
    armada::dds::CheckedPubSubType<msg::PolicyEmbedding> checked;
    const auto sample = armada::dds::example_sample<msg::PolicyEmbedding>(1);
    auto payload = serialize_unchecked(sample, checked.m_typeSize);
    msg::PolicyEmbedding decoded;
    REQUIRE(checked.deserialize(&payload, &decoded));
    CHECK(decoded == sample);
    CHECK(checked.rejected() == 0);
}

TEST_CASE("an embedding longer than EMBEDDING_DIM_MAX is refused") {
    armada::dds::CheckedPubSubType<msg::PolicyEmbedding> checked;
    auto sample = armada::dds::example_sample<msg::PolicyEmbedding>(1);
    sample.embedding(std::vector<float>(msg::EMBEDDING_DIM_MAX + 1, 0.5F));
    auto payload = serialize_unchecked(sample, checked.m_typeSize * 2);
    // Short ids leave room in the payload: the bound check, not the size check, must catch it.
    REQUIRE(payload.length <= checked.m_typeSize);
    msg::PolicyEmbedding decoded;
    CHECK_FALSE(checked.deserialize(&payload, &decoded));
    CHECK(checked.rejected() == 1);
}

TEST_CASE("a payload larger than the type's maximum is refused before decoding") {
    armada::dds::CheckedPubSubType<msg::PolicyEmbedding> checked;
    auto sample = armada::dds::example_sample<msg::PolicyEmbedding>(1);
    sample.embedding(std::vector<float>(checked.m_typeSize / sizeof(float) + 16, 0.5F));
    auto payload = serialize_unchecked(sample, checked.m_typeSize * 3);
    REQUIRE(payload.length > checked.m_typeSize);
    msg::PolicyEmbedding decoded;
    CHECK_FALSE(checked.deserialize(&payload, &decoded));
    CHECK(decoded.embedding().empty());
    CHECK(checked.rejected() == 1);
}

TEST_CASE("a sequence length field that lies does not allocate and is refused") {
    armada::dds::CheckedPubSubType<msg::PolicyEmbedding> checked;
    const auto sample = armada::dds::example_sample<msg::PolicyEmbedding>(1);
    auto payload = serialize_unchecked(sample, checked.m_typeSize);
    // The embedding's length is the uint32 before its 64 floats, which the 16
    // action sample floats (with their length) and three uint16 follow.
    const std::uint32_t after = 3 * sizeof(std::uint16_t) + 16 * sizeof(float) + sizeof(std::uint32_t);
    const std::uint32_t offset = payload.length - after - 64 * sizeof(float) - sizeof(std::uint32_t);
    const std::uint32_t claimed = 0xFFFFFFF0U;
    std::memcpy(payload.data + offset, &claimed, sizeof(claimed));
    msg::PolicyEmbedding decoded;
    CHECK_FALSE(checked.deserialize(&payload, &decoded));
    CHECK(decoded.embedding().size() < 1000);
}

TEST_CASE("a truncated payload is refused") {
    armada::dds::CheckedPubSubType<msg::Assignment> checked;
    const auto sample = armada::dds::example_sample<msg::Assignment>(3);
    auto payload = serialize_unchecked(sample, checked.m_typeSize);
    payload.length /= 2;
    msg::Assignment decoded;
    CHECK_FALSE(checked.deserialize(&payload, &decoded));
}

TEST_CASE("an operator status claiming more tasks than the array holds is refused") {
    armada::dds::CheckedPubSubType<msg::OperatorStatus> checked;
    auto sample = armada::dds::example_sample<msg::OperatorStatus>(3);
    sample.task_count(msg::OPERATOR_TASKS_MAX + 1);
    auto payload = serialize_unchecked(sample, checked.m_typeSize);
    msg::OperatorStatus decoded;
    CHECK_FALSE(checked.deserialize(&payload, &decoded));
}
