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

std::string common_name(X509* certificate) {
    char name[256] = {};
    X509_NAME_get_text_by_NID(X509_get_subject_name(certificate), NID_commonName, name, sizeof name);
    return name;
}

Result<bool> is_revoked(X509* certificate, const fs::path& crl_file, EVP_PKEY* ca_key) {
    std::FILE* file = std::fopen(crl_file.c_str(), "r");
    if (file == nullptr) {
        return Error{fmt::format("{}: cannot read the revocation list", crl_file.string())};
    }
    std::unique_ptr<X509_CRL, decltype(&X509_CRL_free)> crl(PEM_read_X509_CRL(file, nullptr, nullptr, nullptr),
                                                            X509_CRL_free);
    std::fclose(file);
    if (!crl) {
        return Error{fmt::format("{}: not a PEM revocation list", crl_file.string())};
    }
    if (X509_CRL_verify(crl.get(), ca_key) != 1) {
        return Error{fmt::format("{}: the revocation list is not signed by the fleet's CA", crl_file.string())};
    }
    X509_REVOKED* entry = nullptr;
    return X509_CRL_get0_by_cert(crl.get(), &entry, certificate) == 1;
}

}  // namespace

std::string identity_from_environment() {
    const char* identity = std::getenv("ARMADA_DDS_IDENTITY");
    return identity != nullptr ? identity : "";
}

bool insecure_allowed() {
    const char* insecure = std::getenv("ARMADA_DDS_INSECURE");
    return insecure != nullptr && (std::string_view(insecure) == "1" || std::string_view(insecure) == "true");
}

Result<void> apply_security(const std::string& identity, const std::string& writes_in,
                            eprosima::fastdds::dds::DomainParticipantQos& qos) {
    const fs::path base(identity);
    const fs::path dir = base.parent_path().empty() ? fs::path(".") : base.parent_path();
    const fs::path certificate_file = base.string() + ".pem";
    const fs::path key_file = base.string() + ".key";
    const fs::path ca_file = dir / "ca.pem";
    const fs::path governance_file = dir / "governance.p7s";
    const fs::path permissions_file = dir / "permissions.p7s";
    const fs::path crl_file = dir / "crl.pem";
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
    if (fs::exists(crl_file)) {
        auto revoked = is_revoked(certificate->get(), crl_file, ca_key);
        if (!revoked) {
            return revoked.error();
        }
        if (revoked.value()) {
            return Error{fmt::format("{}: the identity certificate is revoked ({}); ask for a new identity",
                                     certificate_file.string(), crl_file.string())};
        }
    }
    for (const std::string_view role : {"robot/", "operator/"}) {
        if (writes_in.starts_with(role)) {
            const std::string name = common_name(certificate->get());
            const std::string id = writes_in.substr(role.size());
            if (name != id) {
                return Error{fmt::format(
                    "ARMADA_DDS_IDENTITY={}: the certificate is CN={}, but this process runs as {} '{}'; an "
                    "identity may publish under its own id only",
                    identity, name, role.substr(0, role.size() - 1), id)};
            }
        }
    }
    auto file_uri = [](const fs::path& p) { return "file://" + fs::absolute(p).string(); };
    auto& properties = qos.properties().properties();
    properties.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    properties.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file_uri(ca_file));
    properties.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file_uri(certificate_file));
    properties.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file_uri(key_file));
    if (fs::exists(crl_file)) {
        properties.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_crl", file_uri(crl_file));
    }
    properties.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    properties.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", file_uri(ca_file));
    properties.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", file_uri(governance_file));
    properties.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", file_uri(permissions_file));
    properties.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
    return success();
}

}  // namespace armada::dds
