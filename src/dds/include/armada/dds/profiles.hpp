#pragma once

// The one place that loads Fast DDS XML profiles.
//
// Profiles are named by what they are for: "loopback" (tests, benchmarks, the
// demo), "lan" (a robot LAN with multicast), "discovery-client" (through a
// Discovery Server), or a path to a site's own XML file, which must define a
// participant profile named "armada_participant". config/qos.xml (the QoS of
// every topic) is loaded with each of them.

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <chrono>
#include <filesystem>
#include <string>

#include "armada/common/result.hpp"

namespace armada::dds {

struct ProfileChoice {
    std::filesystem::path xml_file;   // the transport and discovery file
    std::string participant_profile;  // the participant profile it defines
    bool networked = true;            // reaches other hosts: DDS Security or --insecure
};

// Maps a profile name or XML path to the file and participant profile.
Result<ProfileChoice> resolve_profile(const std::string& profile);

// Loads Fast DDS's own defaults first (load_profiles(), so that default QoS
// honour FASTRTPS_DEFAULT_PROFILES_FILE), then qos.xml and the chosen file.
// A stray DEFAULT_FASTRTPS_PROFILES.xml in the working directory is skipped
// (SKIP_DEFAULT_XML_FILE) unless the environment asks otherwise.
// Idempotent; each file is parsed once per process.
Result<void> load_profiles(const ProfileChoice& choice);

// The participant lease of a profile (how long a killed process's entities
// outlive it in its peers): fault timings that must outlast it derive from it.
// An infinite lease counts as an hour.
Result<std::chrono::nanoseconds> participant_lease(const std::string& profile);
// The lease a participant QoS sets, infinite counting as an hour.
std::chrono::nanoseconds lease_of(const eprosima::fastdds::dds::DomainParticipantQos& qos);
// As above, or 4 s (the loopback profile's) when the profile does not load;
// creating the participant then fails with the reason.
std::chrono::nanoseconds participant_lease_or_default(const std::string& profile);

}  // namespace armada::dds
