#include "fastdds_log_bridge.hpp"

#include <spdlog/spdlog.h>
#include <fastdds/dds/log/Log.hpp>

#include <atomic>
#include <memory>
#include <string>

namespace armada::dds {

namespace {

using eprosima::fastdds::dds::Log;

// Fast DDS 2.9 logs this whenever the SHM transport recycles a buffer, also
// when nothing is lost (eProsima/Fast-DDS#6206): noise at warn level.
bool is_spurious_warning(const Log::Entry& entry) {
    return entry.message.find("Buffer is being invalidated, segment_size may be insufficient") != std::string::npos;
}

// Said for every reader and writer in different partitions (armada's
// identities, sources.hpp): shown once per process, then at debug.
bool is_repeated_partition_warning(const Log::Entry& entry) {
    static std::atomic<bool> shown = false;
    return entry.message.find("Different Partitions") != std::string::npos && shown.exchange(true);
}

class SpdlogConsumer : public eprosima::fastdds::dds::LogConsumer {
public:
    void Consume(const Log::Entry& entry) override {
        const char* category = entry.context.category ? entry.context.category : "fastdds";
        if (entry.kind == Log::Kind::Warning && (is_spurious_warning(entry) || is_repeated_partition_warning(entry))) {
            spdlog::debug("fastdds [{}] {}", category, entry.message);
            return;
        }
        switch (entry.kind) {
            case Log::Kind::Error: spdlog::error("fastdds [{}] {}", category, entry.message); break;
            case Log::Kind::Warning: spdlog::warn("fastdds [{}] {}", category, entry.message); break;
            case Log::Kind::Info: spdlog::debug("fastdds [{}] {}", category, entry.message); break;
        }
    }
};

}  // namespace

void install_fastdds_log_bridge() {
    // Fast DDS's log thread may still flush into spdlog while statics are
    // destroyed at exit. Function statics die in reverse order of construction,
    // so construct spdlog's registry before Fast DDS's log resources.
    spdlog::default_logger();
    Log::ClearConsumers();
    Log::RegisterConsumer(std::make_unique<SpdlogConsumer>());
    Log::SetVerbosity(Log::Kind::Warning);
}

}  // namespace armada::dds
