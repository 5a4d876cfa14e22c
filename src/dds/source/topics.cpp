#include "armada/dds/topics.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "armada/dds/checked_type.hpp"

namespace armada::dds {

const std::vector<TopicInfo>& topic_catalogue() {
    static const std::vector<TopicInfo> catalogue = [] {
        std::vector<TopicInfo> topics;
        for_each_topic_type([&topics]<class T>() {
            typename TopicTraits<T>::PubSubType type;
            topics.push_back({std::string(TopicTraits<T>::name), type.getName(), std::string(TopicTraits<T>::profile),
                              type.m_typeSize});
        });
        return topics;
    }();
    return catalogue;
}

void report_rejected_sample(std::string_view topic, const char* reason, std::uint64_t count) {
    if (count == 1 || count % 1000 == 0) {
        spdlog::warn("rejected a sample on {}: {} ({} rejected so far)", topic, reason, count);
    }
}

}  // namespace armada::dds
