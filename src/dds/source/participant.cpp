#include "armada/dds/participant.hpp"

#include <fastrtps/config.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "armada/dds/profiles.hpp"
#include "armada/dds/security.hpp"

namespace armada::dds {

namespace {

using eprosima::fastrtps::types::ReturnCode_t;

const char* return_code_name(const ReturnCode_t& rc) {
    switch (rc()) {
        case ReturnCode_t::RETCODE_OK: return "OK";
        case ReturnCode_t::RETCODE_ERROR: return "ERROR";
        case ReturnCode_t::RETCODE_UNSUPPORTED: return "UNSUPPORTED";
        case ReturnCode_t::RETCODE_BAD_PARAMETER: return "BAD_PARAMETER";
        case ReturnCode_t::RETCODE_PRECONDITION_NOT_MET: return "PRECONDITION_NOT_MET";
        case ReturnCode_t::RETCODE_OUT_OF_RESOURCES: return "OUT_OF_RESOURCES";
        case ReturnCode_t::RETCODE_NOT_ENABLED: return "NOT_ENABLED";
        case ReturnCode_t::RETCODE_IMMUTABLE_POLICY: return "IMMUTABLE_POLICY";
        case ReturnCode_t::RETCODE_INCONSISTENT_POLICY: return "INCONSISTENT_POLICY";
        case ReturnCode_t::RETCODE_ALREADY_DELETED: return "ALREADY_DELETED";
        case ReturnCode_t::RETCODE_TIMEOUT: return "TIMEOUT";
        case ReturnCode_t::RETCODE_NO_DATA: return "NO_DATA";
        case ReturnCode_t::RETCODE_ILLEGAL_OPERATION: return "ILLEGAL_OPERATION";
        default: return "UNKNOWN";
    }
}

std::string profile_or_default(const std::string& profile, std::string_view default_stem, std::string_view role) {
    return profile.empty() ? fmt::format("{}.{}", default_stem, role) : profile;
}

constexpr auto removed_writer_kept = std::chrono::minutes(1);

// "armada exclusive=<partition> started_ns=<ns>" in the user data of a
// participant that holds a robot's or an operator's id.
std::string user_data_text(const std::string& exclusive, std::int64_t started_ns) {
    return fmt::format("armada exclusive={} started_ns={}", exclusive, started_ns);
}

struct AnnouncedIdentity {
    std::string exclusive;
    std::int64_t started_ns = 0;
};

std::optional<AnnouncedIdentity> parse_user_data(const std::vector<unsigned char>& data) {
    const std::string text(data.begin(), data.end());
    const std::string prefix = "armada exclusive=";
    const std::string started_key = " started_ns=";
    const auto started = text.find(started_key);
    if (!text.starts_with(prefix) || started == std::string::npos) {
        return std::nullopt;
    }
    AnnouncedIdentity identity;
    identity.exclusive = text.substr(prefix.size(), started - prefix.size());
    try {
        identity.started_ns = std::stoll(text.substr(started + started_key.size()));
    } catch (const std::exception&) {
        return std::nullopt;
    }
    return identity;
}

void set_partitions(fdds::PartitionQosPolicy& policy, const std::vector<std::string>& partitions) {
    policy.clear();
    for (const auto& partition : partitions) {
        policy.push_back(partition.c_str());
    }
}

// A reliable reader that takes on arrival keeps every sample until taken: with
// KEEP_LAST, a burst of samples another writer sends for the same instance
// (refused once read, sources.hpp) could push a rightful one out first.
// A full instance refuses a sample until one is taken (reliable: it is sent again).
void keep_until_taken(fdds::DataReaderQos& qos) {
    constexpr int per_instance = 4;
    qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    auto& limits = qos.resource_limits();
    if (limits.max_samples_per_instance > 0 && limits.max_samples_per_instance < per_instance) {
        limits.max_samples_per_instance = per_instance;
    }
    if (limits.max_samples > 0 && limits.max_samples_per_instance > 0) {
        const int instances = std::max(limits.max_instances, 1);
        limits.max_samples = std::max(limits.max_samples, instances * limits.max_samples_per_instance);
    }
}

}  // namespace

// Records writers' partitions before Fast DDS pairs them, notices a second
// participant with this one's exclusive identity, and hands every discovery
// event on to the application's listener.
class Participant::DiscoveryListener final : public fdds::DomainParticipantListener {
public:
    struct Identity {
        std::string writes_in;
        bool exclusive = false;
        bool secured = false;  // a peer's claim counts only with a certificate of its id
        std::int64_t started_ns = 0;
        std::chrono::nanoseconds confirm_after{};  // a claim that outlasts this is a live process
    };

    DiscoveryListener(detail::WriterDirectory& writers, fdds::DomainParticipantListener* next, Identity identity)
        : writers_(writers), next_(next), identity_(std::move(identity)) {}

    void set_own_prefix(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) {
        std::lock_guard lock(mutex_);
        own_prefix_ = prefix;
    }

    void on_participant_discovery(fdds::DomainParticipant* participant,
                                  eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
        using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
        if (identity_.exclusive) {
            const auto& peer = info.info;
            if (info.status == Status::DISCOVERED_PARTICIPANT || info.status == Status::CHANGED_QOS_PARTICIPANT) {
                const auto announced = parse_user_data(peer.m_userData.data_vec());
                if (announced && announced->exclusive == identity_.writes_in) {
                    note_claim(peer.m_participantName.to_string(), announced->started_ns, peer.m_guid.guidPrefix);
                }
            } else {
                std::lock_guard lock(mutex_);  // gone (a dead process a discovery server still relayed)
                claims_.erase(peer.m_guid.guidPrefix);
            }
        }
        if (next_ != nullptr) {
            next_->on_participant_discovery(participant, std::move(info));
        }
    }

    void on_publisher_discovery(fdds::DomainParticipant* participant,
                                eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
        using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo;
        const fdds::InstanceHandle_t handle(info.info.guid());
        if (info.status == Status::REMOVED_WRITER) {
            writers_.removed(handle);
        } else {
            writers_.discovered(handle, info.info.m_qos.m_partition.names());
        }
        if (next_ != nullptr) {
            next_->on_publisher_discovery(participant, std::move(info));
        }
    }

    void on_subscriber_discovery(fdds::DomainParticipant* participant,
                                 eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
        if (next_ != nullptr) {
            next_->on_subscriber_discovery(participant, std::move(info));
        }
    }

#if HAVE_SECURITY
    void onParticipantAuthentication(fdds::DomainParticipant* participant,
                                     eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
        {
            std::lock_guard lock(mutex_);
            if (info.status == eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT) {
                authorized_.insert(info.guid.guidPrefix);
            } else {
                authorized_.erase(info.guid.guidPrefix);
            }
        }
        if (next_ != nullptr) {
            next_->onParticipantAuthentication(participant, std::move(info));
        }
    }
#endif

    // A claim on this identity that has lasted confirm_after, one by an older
    // process first (with three of one id, the middle one must stop too).
    std::optional<IdentityConflict> conflict() const {
        const auto now = std::chrono::steady_clock::now();
        std::lock_guard lock(mutex_);
        const Claim* found = nullptr;
        for (const auto& [prefix, claim] : claims_) {
            if (now - claim.first_seen < identity_.confirm_after || !certified(prefix)) {
                continue;
            }
            if (found == nullptr || (claim.conflict.other_is_older && !found->conflict.other_is_older)) {
                found = &claim;
            }
        }
        if (found == nullptr) {
            return std::nullopt;
        }
        if (!found->reported && found->conflict.other_is_older) {
            found->reported = true;
            spdlog::error("'{}' already writes as {} (started first): this process is a duplicate of it",
                          found->conflict.other_name, identity_.writes_in);
        }
        return found->conflict;
    }

private:
    struct Claim {
        IdentityConflict conflict;
        std::chrono::steady_clock::time_point first_seen;
        mutable bool reported = false;
    };

    // Under DDS Security a claim counts only from an authenticated peer whose
    // certificate subject is this one's: PKI-DH derives the first 48 bits of a
    // participant's GUID from its subject and checks that in the handshake (the
    // announced identity token itself is not checked against the certificate).
    bool certified(const eprosima::fastrtps::rtps::GuidPrefix_t& peer) const {
        if (!identity_.secured) {
            return true;
        }
        return authorized_.count(peer) != 0 && std::equal(peer.value, peer.value + 6, own_prefix_.value);
    }

    void note_claim(const std::string& name, std::int64_t other_started_ns,
                    const eprosima::fastrtps::rtps::GuidPrefix_t& other_prefix) {
        std::lock_guard lock(mutex_);
        if (claims_.count(other_prefix) != 0) {
            return;
        }
        // Both sides must agree on who is the duplicate: the later start, ties by GUID.
        const bool other_is_older = other_started_ns < identity_.started_ns ||
                                    (other_started_ns == identity_.started_ns && other_prefix < own_prefix_);
        claims_.emplace(other_prefix, Claim{IdentityConflict{identity_.writes_in, name, other_is_older},
                                            std::chrono::steady_clock::now()});
        if (!other_is_older) {
            spdlog::warn("'{}' started later with this process's identity {}: it stops if it stays", name,
                         identity_.writes_in);
        }
    }

    detail::WriterDirectory& writers_;
    fdds::DomainParticipantListener* next_;
    const Identity identity_;
    mutable std::mutex mutex_;
    eprosima::fastrtps::rtps::GuidPrefix_t own_prefix_;
    std::map<eprosima::fastrtps::rtps::GuidPrefix_t, Claim> claims_;
    std::set<eprosima::fastrtps::rtps::GuidPrefix_t> authorized_;  // authenticated peers (DDS Security)
};

namespace detail {

void WriterDirectory::discovered(const fdds::InstanceHandle_t& writer, std::vector<std::string> partitions) {
    std::lock_guard lock(mutex_);
    auto [entry, first] = writers_.try_emplace(writer, Entry{Origin{partitions, false}, std::nullopt});
    entry->second.removed_at.reset();  // back after a lost lease: not to be forgotten
    // armada's writers keep their partitions; DDS Security does not stop a
    // matched writer from moving into a partition it may not publish in.
    if (!first && entry->second.origin.partitions != partitions) {
        entry->second.origin.moved = true;
    }
}

void WriterDirectory::removed(const fdds::InstanceHandle_t& writer) {
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard lock(mutex_);
    if (auto found = writers_.find(writer); found != writers_.end()) {
        found->second.removed_at = now;
    }
    std::erase_if(writers_, [now](const auto& entry) {
        return entry.second.removed_at && now - *entry.second.removed_at > removed_writer_kept;
    });
}

std::optional<WriterDirectory::Origin> WriterDirectory::origin_of(const fdds::InstanceHandle_t& writer) const {
    std::lock_guard lock(mutex_);
    if (auto found = writers_.find(writer); found != writers_.end()) {
        return found->second.origin;
    }
    return std::nullopt;
}

void ReaderListenerBase::report_forged(const fdds::SampleInfo& info, const std::vector<std::string>& partitions,
                                       const std::string& why) {
    status.update([](EndpointCounters& c) { ++c.forged; });
    std::lock_guard lock(reported_mutex_);
    if (reported_.insert(info.publication_handle).second) {
        spdlog::warn(
            "{}: refused samples of a writer in {}: {}", topic,
            partitions.empty() ? std::string("the default partition") : fmt::format("{}", fmt::join(partitions, ",")),
            why);
    }
}

Result<void> set_subscriber_partitions(ReaderHandle& handle, const std::vector<std::string>& partitions) {
    if (handle.own_subscriber == nullptr) {
        return Error{fmt::format("the reader of {} has no partitions of its own", handle.topic)};
    }
    std::lock_guard lock(handle.participant->mutex_);
    fdds::SubscriberQos qos = handle.own_subscriber->get_qos();
    set_partitions(qos.partition(), partitions);
    return check_return(handle.own_subscriber->set_qos(qos), "setting the partitions of the reader", handle.topic);
}

Result<void> check_return(ReturnCode_t rc, std::string_view what, std::string_view topic) {
    if (rc == ReturnCode_t::RETCODE_OK) {
        return success();
    }
    return Error{fmt::format("{} on topic {} failed: {}", what, topic, return_code_name(rc))};
}

void WriterListener::on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) {
    status.update([&](EndpointCounters& c) { c.matched = s.current_count; });
}

void WriterListener::on_offered_deadline_missed(fdds::DataWriter*, const fdds::OfferedDeadlineMissedStatus& s) {
    status.update([&](EndpointCounters& c) { c.deadline_missed = static_cast<std::uint64_t>(s.total_count); });
}

void WriterListener::on_liveliness_lost(fdds::DataWriter*, const fdds::LivelinessLostStatus& s) {
    status.update([&](EndpointCounters& c) { c.liveliness_events = static_cast<std::uint64_t>(s.total_count); });
}

void ReaderListenerBase::on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& s) {
    status.update([&](EndpointCounters& c) { c.matched = s.current_count; });
}

void ReaderListenerBase::on_requested_deadline_missed(fdds::DataReader*, const fdds::RequestedDeadlineMissedStatus& s) {
    status.update([&](EndpointCounters& c) { c.deadline_missed = static_cast<std::uint64_t>(s.total_count); });
    if (on_deadline) {
        on_deadline(s);
    }
}

void ReaderListenerBase::on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& s) {
    status.update([&](EndpointCounters& c) {
        ++c.liveliness_events;
        c.alive_writers = s.alive_count;
    });
    if (on_liveliness) {
        on_liveliness(s);
    }
}

void ReaderListenerBase::on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& s) {
    status.update([&](EndpointCounters& c) { c.samples_lost = static_cast<std::uint64_t>(s.total_count); });
}

void ReaderListenerBase::on_sample_rejected(fdds::DataReader*, const fdds::SampleRejectedStatus& s) {
    status.update([&](EndpointCounters& c) { c.samples_rejected = static_cast<std::uint64_t>(s.total_count); });
}

WriterHandle::~WriterHandle() {
    if (writer != nullptr) {
        participant->writers_.removed(fdds::InstanceHandle_t(writer->guid()));
        std::lock_guard lock(participant->mutex_);
        participant->publisher_->delete_datawriter(writer);
    }
}

ReaderHandle::~ReaderHandle() {
    if (reader != nullptr) {
        std::lock_guard lock(participant->mutex_);
        fdds::Subscriber* subscriber = own_subscriber != nullptr ? own_subscriber : participant->subscriber_;
        subscriber->delete_datareader(reader);
    }
    if (own_subscriber != nullptr) {
        std::lock_guard lock(participant->mutex_);
        participant->participant_->delete_subscriber(own_subscriber);
    }
}

}  // namespace detail

std::chrono::nanoseconds Participant::lease() const {
    return lease_of(participant_->get_qos());
}

Result<std::shared_ptr<Participant>> Participant::create(const ParticipantOptions& options) {
    auto choice = resolve_profile(options.profile);
    if (!choice) {
        return choice.error();
    }
    if (auto loaded = load_profiles(choice.value()); !loaded) {
        return loaded.error();
    }
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipantQos qos;
    if (factory->get_participant_qos_from_profile(choice->participant_profile, qos) != ReturnCode_t::RETCODE_OK) {
        return Error{fmt::format("participant profile '{}' not found in {}", choice->participant_profile,
                                 choice->xml_file.string())};
    }
    qos.name(options.name);
    const std::string identity = identity_from_environment();
    if (!identity.empty()) {
        if (auto secured = apply_security(identity, options.writes_in, qos); !secured) {
            return secured.error();
        }
    } else if (choice->networked && !insecure_allowed()) {
        return config_error(fmt::format(
            "profile '{}' reaches the network, and no DDS identity is set: set ARMADA_DDS_IDENTITY=<dir>/<id> "
            "(deploy/security/make-credentials.sh makes one), or run without DDS Security with --insecure "
            "(ARMADA_DDS_INSECURE=1)",
            options.profile));
    }
    const std::int64_t started_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
            .count();
    if (options.exclusive) {
        const std::string announced = user_data_text(options.writes_in, started_ns);
        qos.user_data().data_vec(std::vector<unsigned char>(announced.begin(), announced.end()));
    }

    std::shared_ptr<Participant> self(new Participant());
    self->domain_id_ = options.domain_id;
    self->name_ = options.name;
    self->writes_in_ = options.writes_in;
    self->check_sources_ = options.check_sources;
    // A claim on this id must outlast the lease: a dead process's participant
    // lingers that long (a discovery server relays it to newcomers).
    self->discovery_ = std::make_unique<DiscoveryListener>(
        self->writers_, options.listener,
        DiscoveryListener::Identity{options.writes_in, options.exclusive, !identity.empty(), started_ns,
                                    lease_of(qos) + std::chrono::seconds(1)});
    if (!identity.empty()) {
        self->writers_.distrust_default_partition();
    }
    self->participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(options.domain_id), qos,
                                                     self->discovery_.get(), fdds::StatusMask::none());
    if (self->participant_ == nullptr) {
        return Error{
            fmt::format("cannot create DDS participant '{}' on domain {} with profile '{}' ({}): Fast DDS "
                        "refused it (see its log above; often a transport that cannot bind)",
                        options.name, options.domain_id, choice->participant_profile, choice->xml_file.string())};
    }
    self->discovery_->set_own_prefix(self->participant_->guid().guidPrefix);
    fdds::PublisherQos publisher_qos = self->participant_->get_default_publisher_qos();
    fdds::SubscriberQos subscriber_qos = self->participant_->get_default_subscriber_qos();
    if (!options.writes_in.empty()) {
        publisher_qos.partition().push_back(options.writes_in.c_str());
    }
    set_partitions(subscriber_qos.partition(), options.reads_from);
    self->publisher_ = self->participant_->create_publisher(publisher_qos);
    if (self->publisher_ == nullptr) {
        return Error{fmt::format("cannot create the publisher of participant '{}'", options.name)};
    }
    self->subscriber_ = self->participant_->create_subscriber(subscriber_qos);
    if (self->subscriber_ == nullptr) {
        return Error{fmt::format("cannot create the subscriber of participant '{}'", options.name)};
    }
    spdlog::debug("DDS participant '{}' on domain {} with profile {}", options.name, options.domain_id,
                  choice->participant_profile);
    return self;
}

Participant::Participant() = default;

Participant::~Participant() {
    if (participant_ == nullptr) {
        return;
    }
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

std::optional<IdentityConflict> Participant::identity_conflict() const {
    return discovery_->conflict();
}

Result<fdds::Topic*> Participant::find_or_create_topic(const std::string& name,
                                                       const std::function<fdds::TopicDataType*()>& make_type) {
    std::lock_guard lock(mutex_);
    if (auto found = topics_.find(name); found != topics_.end()) {
        return found->second;
    }
    fdds::TypeSupport type(make_type());
    const std::string type_name = type.get_type_name();
    if (participant_->find_type(type_name).empty()) {
        if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
            return Error{fmt::format("cannot register type {} for topic {}", type_name, name)};
        }
    }
    fdds::Topic* topic = participant_->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
    if (topic == nullptr) {
        return Error{fmt::format("cannot create topic {} of type {}", name, type_name)};
    }
    topics_.emplace(name, topic);
    return topic;
}

Result<fdds::DataWriterQos> Participant::writer_profile_qos(std::string_view topic_profile) const {
    const std::string profile = profile_or_default("", topic_profile, "writer");
    fdds::DataWriterQos qos;
    if (publisher_->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
        return Error{fmt::format("no data_writer profile '{}' (config/qos.xml)", profile)};
    }
    return qos;
}

Result<std::unique_ptr<detail::WriterHandle>> Participant::create_writer_handle(fdds::Topic* topic,
                                                                                std::string_view default_profile,
                                                                                const WriterOptions& options) {
    const std::string profile = profile_or_default(options.profile, default_profile, "writer");
    std::lock_guard lock(mutex_);
    fdds::DataWriterQos qos;
    if (publisher_->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
        return Error{
            fmt::format("no data_writer profile '{}' for topic {} (config/qos.xml)", profile, topic->get_name())};
    }
    if (options.adjust_qos) {
        options.adjust_qos(qos);
    }
    auto handle = std::make_unique<detail::WriterHandle>();
    handle->participant = shared_from_this();
    handle->listener = std::make_unique<detail::WriterListener>();
    handle->topic = topic->get_name();
    handle->writer = publisher_->create_datawriter(topic, qos, handle->listener.get(), fdds::StatusMask::all());
    if (handle->writer == nullptr) {
        return Error{
            fmt::format("cannot create the writer of topic {} with profile '{}'{} (inconsistent QoS, or not "
                        "permitted by DDS Security)",
                        topic->get_name(), profile,
                        writes_in_.empty() ? std::string() : fmt::format(" in partition '{}'", writes_in_))};
    }
    writers_.discovered(fdds::InstanceHandle_t(handle->writer->guid()),
                        writes_in_.empty() ? std::vector<std::string>{} : std::vector<std::string>{writes_in_});
    return handle;
}

Result<std::unique_ptr<detail::ReaderHandle>> Participant::create_reader_handle(
    fdds::Topic* topic, std::string_view default_profile, const std::string& profile_name,
    const std::vector<std::string>& partitions, const std::function<void(fdds::DataReaderQos&)>& adjust_qos,
    std::unique_ptr<detail::ReaderListenerBase> listener) {
    const std::string profile = profile_or_default(profile_name, default_profile, "reader");
    std::lock_guard lock(mutex_);
    fdds::DataReaderQos qos;
    if (subscriber_->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
        return Error{
            fmt::format("no data_reader profile '{}' for topic {} (config/qos.xml)", profile, topic->get_name())};
    }
    if (adjust_qos) {
        adjust_qos(qos);
    }
    if (listener->takes_on_arrival && qos.reliability().kind == fdds::RELIABLE_RELIABILITY_QOS) {
        keep_until_taken(qos);
    }
    auto handle = std::make_unique<detail::ReaderHandle>();
    handle->participant = shared_from_this();
    handle->listener = std::move(listener);
    handle->listener->writers = check_sources_ ? &writers_ : nullptr;
    handle->listener->topic = topic->get_name();
    handle->topic = topic->get_name();
    fdds::Subscriber* subscriber = subscriber_;
    if (!partitions.empty()) {
        // Data sharing is decided when the reader is enabled; left automatic, its first partition change announces
        // a different setting, which every remote participant logs as an incompatible update.
        qos.data_sharing().off();
        fdds::SubscriberQos subscriber_qos = participant_->get_default_subscriber_qos();
        set_partitions(subscriber_qos.partition(), partitions);
        handle->own_subscriber = participant_->create_subscriber(subscriber_qos);
        if (handle->own_subscriber == nullptr) {
            return Error{fmt::format("cannot create the subscriber of the reader of topic {} (partitions {})",
                                     topic->get_name(), fmt::join(partitions, ","))};
        }
        subscriber = handle->own_subscriber;
    }
    handle->reader = subscriber->create_datareader(topic, qos, handle->listener.get(), fdds::StatusMask::all());
    if (handle->reader == nullptr) {
        return Error{
            fmt::format("cannot create the reader of topic {} with profile '{}' (inconsistent QoS, or not "
                        "permitted by DDS Security)",
                        topic->get_name(), profile)};
    }
    return handle;
}

}  // namespace armada::dds
