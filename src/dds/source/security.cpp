#include "armada/dds/security.hpp"

#include <fmt/format.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

namespace armada::dds {

namespace fs = std::filesystem;

namespace {

using X509Ptr = std::unique_ptr<X509, decltype(&X509_free)>;

Result<X509Ptr> read_certificate(const fs::path& path) {
    std::FILE* file = std::fopen(path.c_str(), "r");
    if (file == nullptr) {
        return Error{fmt::format("{}: cannot read the certificate", path.string())};
    }
    X509Ptr certificate(PEM_read_X509(file, nullptr, nullptr, nullptr), X509_free);
    std::fclose(file);
    if (!certificate) {
        return Error{fmt::format("{}: not a PEM certificate", path.string())};
    }
    return certificate;
}

std::string time_text(const ASN1_TIME* time) {
    std::tm tm{};
    if (ASN1_TIME_to_tm(time, &tm) != 1) {
        return "an unreadable date";
    }
    char text[32];
    std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S UTC", &tm);
    return text;
}

}  // namespace

std::string identity_from_environment() {
    const char* identity = std::getenv("ARMADA_DDS_IDENTITY");
    return identity != nullptr ? identity : "";
}

Result<void> apply_security(const std::string& identity, eprosima::fastdds::dds::DomainParticipantQos& qos) {
    const fs::path base(identity);
    const fs::path dir = base.parent_path().empty() ? fs::path(".") : base.parent_path();
    const fs::path certificate_file = base.string() + ".pem";
    const fs::path key_file = base.string() + ".key";
    const fs::path ca_file = dir / "ca.pem";
    const fs::path governance_file = dir / "governance.p7s";
    const fs::path permissions_file = dir / "permissions.p7s";
    for (const auto& file : {certificate_file, key_file, ca_file, governance_file, permissions_file}) {
        if (!fs::exists(file)) {
            return Error{
                fmt::format("ARMADA_DDS_IDENTITY={}: {} is missing (deploy/security/make-credentials.sh makes it)",
                            identity, file.string())};
        }
    }
    auto certificate = read_certificate(certificate_file);
    auto ca = read_certificate(ca_file);
    if (!certificate || !ca) {
        return !certificate ? certificate.error() : ca.error();
    }
    if (X509_cmp_current_time(X509_get0_notAfter(certificate->get())) < 0) {
        return Error{fmt::format("{}: the identity certificate expired on {}; make a new one",
                                 certificate_file.string(), time_text(X509_get0_notAfter(certificate->get())))};
    }
    if (X509_cmp_current_time(X509_get0_notBefore(certificate->get())) > 0) {
        return Error{fmt::format("{}: the identity certificate is not valid before {}", certificate_file.string(),
                                 time_text(X509_get0_notBefore(certificate->get())))};
    }
    EVP_PKEY* ca_key = X509_get0_pubkey(ca->get());
    if (ca_key == nullptr || X509_verify(certificate->get(), ca_key) != 1) {
        return Error{fmt::format("{}: the identity certificate is not signed by the fleet's CA {}",
                                 certificate_file.string(), ca_file.string())};
    }
    auto file_uri = [](const fs::path& p) { return "file://" + fs::absolute(p).string(); };
    auto& properties = qos.properties().properties();
    properties.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    properties.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file_uri(ca_file));
    properties.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file_uri(certificate_file));
    properties.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file_uri(key_file));
    properties.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    properties.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", file_uri(ca_file));
    properties.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", file_uri(governance_file));
    properties.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", file_uri(permissions_file));
    properties.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
    return success();
}

}  // namespace armada::dds
