// Every IDL type survives CDR serialisation unchanged, keys included.

#include <catch2/catch.hpp>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "armada/dds/example_samples.hpp"
#include "armada/dds/topics.hpp"

namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;

template <class T>
void check_round_trip() {
    using PubSubType = typename armada::dds::TopicTraits<T>::PubSubType;
    PubSubType type;
    const T original = armada::dds::example_sample<T>(42);
    SerializedPayload_t payload(type.m_typeSize);
    INFO("topic " << armada::dds::TopicTraits<T>::name);
    REQUIRE(type.serialize(const_cast<T*>(&original), &payload));
    REQUIRE(payload.length <= type.m_typeSize);
    T decoded;
    REQUIRE(type.deserialize(&payload, &decoded));
    CHECK(decoded == original);

    // A different sample must differ, or the equality above proves nothing.
    CHECK_FALSE(armada::dds::example_sample<T>(43) == original);

    // Keys: equal samples give equal instance handles, different robots different ones.
    eprosima::fastrtps::rtps::InstanceHandle_t key_a;
    eprosima::fastrtps::rtps::InstanceHandle_t key_b;
    eprosima::fastrtps::rtps::InstanceHandle_t key_c;
    T other = armada::dds::example_sample<T>(43);
    REQUIRE(type.getKey(const_cast<T*>(&original), &key_a, false));
    REQUIRE(type.getKey(&decoded, &key_b, false));
    REQUIRE(type.getKey(&other, &key_c, false));
    CHECK(key_a == key_b);
    CHECK(key_a != key_c);
}

}  // namespace

TEST_CASE("every topic type round-trips through CDR") {
    armada::dds::for_each_topic_type([]<class T>() { check_round_trip<T>(); });
}

TEST_CASE("every topic type is keyed") {
    armada::dds::for_each_topic_type([]<class T>() {
        typename armada::dds::TopicTraits<T>::PubSubType type;
        INFO("topic " << armada::dds::TopicTraits<T>::name);
        CHECK(type.m_isGetKeyDefined);
    });
}

TEST_CASE("the topic catalogue lists every type once with its QoS profile") {
    const auto& topics = armada::dds::topic_catalogue();
    REQUIRE(topics.size() == 21);
    for (const auto& topic : topics) {
        CHECK(topic.name == "armada/" + topic.profile);
        CHECK(topic.type_name.rfind("armada::msg::", 0) == 0);
        CHECK(topic.max_serialized_bytes > 0);
    }
}
