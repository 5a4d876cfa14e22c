#pragma once

// DDS Security for a participant (PKI-DH authentication, Access-Permissions,
// AES-GCM-GMAC), from an identity made by deploy/security/make-credentials.sh:
// ARMADA_DDS_IDENTITY=<dir>/<id> names <id>.pem and <id>.key; the folder holds
// ca.pem, governance.p7s and permissions.p7s. The files are checked before
// Fast DDS sees them, so a missing file, an expired certificate or one the
// fleet's CA did not sign is an error that says so (Fast DDS only refuses
// the participant).

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <string>

#include "armada/common/result.hpp"

namespace armada::dds {

// The identity from the environment, or empty when security is off.
std::string identity_from_environment();

// Checks the identity's files and adds the security plugins' properties to qos.
Result<void> apply_security(const std::string& identity, eprosima::fastdds::dds::DomainParticipantQos& qos);

}  // namespace armada::dds
