#include "armada/dds/profiles.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <unistd.h>
#include <array>
#include <cstdlib>
#include <mutex>
#include <set>
#include <system_error>

#include "armada/common/config_dir.hpp"
#include "fastdds_log_bridge.hpp"

namespace armada::dds {

namespace {

namespace fs = std::filesystem;
using eprosima::fastdds::dds::DomainParticipantFactory;
using eprosima::fastrtps::types::ReturnCode_t;

struct BuiltinProfile {
    const char* name;
    const char* file;
    const char* participant_profile;
    bool networked;
};

constexpr std::array<BuiltinProfile, 5> builtin_profiles{{
    {"loopback", "loopback.xml", "armada_loopback", false},
    {"loopback-udp", "loopback.xml", "armada_loopback_udp", false},
    {"loopback-long-lease", "loopback.xml", "armada_loopback_long_lease", false},
    {"lan", "lan.xml", "armada_lan", true},
    {"discovery-client", "discovery-client.xml", "armada_discovery_client", true},
}};

constexpr const char* custom_participant_profile = "armada_participant";

std::mutex load_mutex;
std::set<fs::path> loaded_files;
bool fastdds_defaults_loaded = false;

Result<void> load_file_once(const fs::path& file) {
    if (loaded_files.count(file) != 0) {
        return success();
    }
    if (!fs::is_regular_file(file)) {
        return Error{fmt::format("Fast DDS profile file {} does not exist", file.string())};
    }
    const ReturnCode_t rc = DomainParticipantFactory::get_instance()->load_XML_profiles_file(file.string());
    if (rc != ReturnCode_t::RETCODE_OK) {
        return Error{
            fmt::format("Fast DDS rejected the profile file {} (XML syntax or an unknown element; "
                        "the Fast DDS log above names it)",
                        file.string())};
    }
    loaded_files.insert(file);
    return success();
}

}  // namespace

Result<ProfileChoice> resolve_profile(const std::string& profile) {
    for (const auto& builtin : builtin_profiles) {
        if (profile == builtin.name) {
            return ProfileChoice{config_dir() / builtin.file, builtin.participant_profile, builtin.networked};
        }
    }
    if (profile.ends_with(".xml")) {
        return ProfileChoice{fs::absolute(profile), custom_participant_profile, true};  // a site's own: assume so
    }
    return Error{
        fmt::format("unknown DDS profile '{}' (expected loopback, loopback-udp, loopback-long-lease, lan, "
                    "discovery-client or a path to an "
                    "XML file)",
                    profile)};
}

Result<void> load_profiles(const ProfileChoice& choice) {
    std::lock_guard lock(load_mutex);
    if (!fastdds_defaults_loaded) {
        install_fastdds_log_bridge();
        // 0: keep a value the operator set on purpose.
        setenv("SKIP_DEFAULT_XML_FILE", "1", 0);
        if (DomainParticipantFactory::get_instance()->load_profiles() != ReturnCode_t::RETCODE_OK) {
            const char* env_file = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
            return Error{
                fmt::format("Fast DDS could not load its default profiles{}",
                            env_file ? fmt::format(" (FASTRTPS_DEFAULT_PROFILES_FILE={})", env_file) : std::string())};
        }
        fastdds_defaults_loaded = true;
    }
    if (auto qos = load_file_once(config_dir() / "qos.xml"); !qos) {
        return qos;
    }
    if (auto transport = load_file_once(choice.xml_file); !transport) {
        return transport;
    }
    eprosima::fastdds::dds::DomainParticipantQos qos;
    if (DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(choice.participant_profile, qos) !=
        ReturnCode_t::RETCODE_OK) {
        return Error{fmt::format("profile file {} defines no participant profile '{}'", choice.xml_file.string(),
                                 choice.participant_profile)};
    }
    return success();
}

Result<std::chrono::nanoseconds> participant_lease(const std::string& profile) {
    auto choice = resolve_profile(profile);
    if (!choice) {
        return choice.error();
    }
    if (auto loaded = load_profiles(choice.value()); !loaded) {
        return loaded.error();
    }
    eprosima::fastdds::dds::DomainParticipantQos qos;
    if (DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(choice->participant_profile, qos) !=
        ReturnCode_t::RETCODE_OK) {
        return Error{fmt::format("profile file {} defines no participant profile '{}'", choice->xml_file.string(),
                                 choice->participant_profile)};
    }
    return lease_of(qos);
}

std::chrono::nanoseconds lease_of(const eprosima::fastdds::dds::DomainParticipantQos& qos) {
    const auto& lease = qos.wire_protocol().builtin.discovery_config.leaseDuration;
    if (lease == eprosima::fastrtps::c_TimeInfinite) {
        return std::chrono::hours(1);  // timings past it would never fire: an hour is ample
    }
    return std::chrono::seconds(lease.seconds) + std::chrono::nanoseconds(lease.nanosec);
}

std::chrono::nanoseconds participant_lease_or_default(const std::string& profile) {
    auto lease = participant_lease(profile);
    return lease ? lease.value() : std::chrono::seconds(4);
}

}  // namespace armada::dds
