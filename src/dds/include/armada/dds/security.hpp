#pragma once

// DDS Security for a participant (PKI-DH authentication, Access-Permissions,
// AES-GCM-GMAC), from an identity made by deploy/security/make-credentials.sh:
// ARMADA_DDS_IDENTITY=<dir>/<id> names <id>.pem and <id>.key; the folder holds
// ca.pem, governance.p7s, permissions.p7s and crl.pem (revoked identities). The files are checked before
// Fast DDS sees them, so a missing file, an expired certificate or one the
// fleet's CA did not sign is an error that says so (Fast DDS only refuses
// the participant).

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <string>

#include "armada/common/result.hpp"

namespace armada::dds {

// The identity from the environment, or empty when security is off.
std::string identity_from_environment();

// ARMADA_DDS_INSECURE=1 (what --insecure sets): a networked profile may run
// without an identity.
bool insecure_allowed();

// Checks the identity's files (and, with the folder's crl.pem, that it is not
// revoked) and adds the security plugins' properties to qos. A robot or an
// operator (`writes_in` "robot/<id>", "operator/<id>") must hold the identity
// of its own id: permissions let it publish there only.
Result<void> apply_security(const std::string& identity, const std::string& writes_in,
                            eprosima::fastdds::dds::DomainParticipantQos& qos);

}  // namespace armada::dds
