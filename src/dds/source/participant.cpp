#include "armada/dds/participant.hpp"

#include <fmt/format.h>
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

}  // namespace

namespace detail {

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
        std::lock_guard lock(participant->mutex_);
        participant->publisher_->delete_datawriter(writer);
    }
}

ReaderHandle::~ReaderHandle() {
    if (reader != nullptr) {
        std::lock_guard lock(participant->mutex_);
        participant->subscriber_->delete_datareader(reader);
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
        if (auto secured = apply_security(identity, qos); !secured) {
            return secured.error();
        }
    }

    std::shared_ptr<Participant> self(new Participant());
    self->domain_id_ = options.domain_id;
    self->name_ = options.name;
    self->participant_ =
        factory->create_participant(static_cast<fdds::DomainId_t>(options.domain_id), qos, options.listener,
                                    options.listener ? fdds::StatusMask::none() : fdds::StatusMask::all());
    if (self->participant_ == nullptr) {
        return Error{
            fmt::format("cannot create DDS participant '{}' on domain {} with profile '{}' ({}): Fast DDS "
                        "refused it (see its log above; often a transport that cannot bind)",
                        options.name, options.domain_id, choice->participant_profile, choice->xml_file.string())};
    }
    fdds::PublisherQos publisher_qos = self->participant_->get_default_publisher_qos();
    fdds::SubscriberQos subscriber_qos = self->participant_->get_default_subscriber_qos();
    if (!options.partition.empty()) {
        publisher_qos.partition().push_back(options.partition.c_str());
        subscriber_qos.partition().push_back(options.partition.c_str());
    }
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

Participant::~Participant() {
    if (participant_ == nullptr) {
        return;
    }
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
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
            fmt::format("cannot create the writer of topic {} with profile '{}' (inconsistent QoS, or not "
                        "permitted by DDS Security)",
                        topic->get_name(), profile)};
    }
    return handle;
}

Result<std::unique_ptr<detail::ReaderHandle>> Participant::create_reader_handle(
    fdds::Topic* topic, std::string_view default_profile, const std::string& profile_name,
    const std::function<void(fdds::DataReaderQos&)>& adjust_qos, std::unique_ptr<detail::ReaderListenerBase> listener) {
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
    auto handle = std::make_unique<detail::ReaderHandle>();
    handle->participant = shared_from_this();
    handle->listener = std::move(listener);
    handle->topic = topic->get_name();
    handle->reader = subscriber_->create_datareader(topic, qos, handle->listener.get(), fdds::StatusMask::all());
    if (handle->reader == nullptr) {
        return Error{
            fmt::format("cannot create the reader of topic {} with profile '{}' (inconsistent QoS, or not "
                        "permitted by DDS Security)",
                        topic->get_name(), profile)};
    }
    return handle;
}

}  // namespace armada::dds
