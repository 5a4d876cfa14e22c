#pragma once

// Participants, topics, writers and readers of armada, with their QoS from
// config/qos.xml. Every creation is checked; a failure comes back as an Error
// naming the entity, the topic and the profile. Fast DDS never throws, and
// neither does this layer.

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/dds/checked_type.hpp"
#include "armada/dds/endpoint_status.hpp"
#include "armada/dds/raw_type.hpp"
#include "armada/dds/sources.hpp"
#include "armada/dds/topics.hpp"

namespace armada::dds {

namespace fdds = eprosima::fastdds::dds;

struct ParticipantOptions {
    int domain_id = 0;
    std::string profile = "loopback";  // see profiles.hpp
    std::string name = "armada";       // participant name seen by discovery tools
    // Set at creation so that no discovery event is missed; must outlive the participant.
    fdds::DomainParticipantListener* listener = nullptr;
    // The partition of every writer: the process's identity (sources.hpp), e.g.
    // "robot/r1"; empty: the default partition (tools, tests, bridges).
    std::string writes_in{};
    // The partitions readers read from unless a reader names its own: every
    // one, the default partition included.
    std::vector<std::string> reads_from{"", "*"};
    // A robot's or operator's id is one process: another participant writing
    // in writes_in is reported by Participant::identity_conflict().
    bool exclusive = false;
    // Readers refuse samples from a writer outside the sender's partition
    // (sources.hpp); off only for a tool that reads relayed copies.
    bool check_sources = true;
};

// Another live participant that writes in this one's exclusive partition.
struct IdentityConflict {
    std::string partition;
    std::string other_name;       // its participant name
    bool other_is_older = false;  // it started first: this one is the duplicate
};

struct WriterOptions {
    std::string profile;                                   // empty: "<topic>.writer" from qos.xml
    std::function<void(fdds::DataWriterQos&)> adjust_qos;  // e.g. ownership strength from config
};

template <class T>
struct ReaderOptions {
    std::string profile;  // empty: "<topic>.reader" from qos.xml
    // The partitions this reader reads from (its own subscriber); empty: the
    // participant's reads_from. Reader::set_partitions changes them.
    std::vector<std::string> partitions;
    std::function<void(fdds::DataReaderQos&)> adjust_qos;
    // Called on the Fast DDS listener thread for every taken sample, valid or
    // not (info.valid_data is false for disposed or unregistered instances).
    // Keep it short: hand work to a queue. Without it, samples wait for take().
    std::function<void(const T& sample, const fdds::SampleInfo& info)> on_sample;
    std::function<void(const fdds::LivelinessChangedStatus&)> on_liveliness_changed;
    std::function<void(const fdds::RequestedDeadlineMissedStatus&)> on_deadline_missed;
};

class Participant;

namespace detail {

// The partitions of every writer this participant has discovered (and of its
// own), recorded before Fast DDS pairs it with a reader, so that each sample's
// sender is known when it arrives. Removed writers are kept a minute: their
// last samples may still wait in a reader.
class WriterDirectory {
public:
    struct Origin {
        std::vector<std::string> partitions;  // as first discovered
        bool moved = false;                   // it changed them since: nothing of it is trusted
    };
    // First discovery, or a change of its QoS.
    void discovered(const fdds::InstanceHandle_t& writer, std::vector<std::string> partitions);
    void removed(const fdds::InstanceHandle_t& writer);
    // Empty optional: a writer never discovered.
    std::optional<Origin> origin_of(const fdds::InstanceHandle_t& writer) const;
    // Under DDS Security no identity may publish in the default partition:
    // a writer there is not trusted either.
    void distrust_default_partition() { default_trusted_ = false; }
    bool default_trusted() const { return default_trusted_; }

private:
    struct Entry {
        Origin origin;
        std::optional<std::chrono::steady_clock::time_point> removed_at;
    };
    mutable std::mutex mutex_;
    std::map<fdds::InstanceHandle_t, Entry> writers_;
    std::atomic<bool> default_trusted_{true};
};

// Refuses samples whose ids claim another sender than the partition of the
// writer they came from (sources.hpp), and samples of a writer that changed
// its partitions after discovery; a dispose or unregister only from a writer
// whose samples of that instance were taken.
template <class T>
class SourceGuard {
public:
    using Report = std::function<void(const std::vector<std::string>& partitions, const std::string& why)>;

    // True when `sample` may be handed on; `forged` is called for a refused one.
    bool admit(const T& sample, const fdds::SampleInfo& info, const WriterDirectory& writers, const Report& forged) {
        if constexpr (requires { rightful_partitions(sample); }) {
            if (info.publication_handle == fdds::HANDLE_NIL) {
                return true;  // an instance state Fast DDS made itself
            }
            const auto origin = writers.origin_of(info.publication_handle);
            if (!origin) {
                forged({}, "from a writer never discovered");
                return false;
            }
            if (origin->moved) {
                forged(origin->partitions, "from a writer that changed its partitions after it was discovered");
                return false;
            }
            std::lock_guard lock(mutex_);
            const auto wrote = [&](const std::vector<fdds::InstanceHandle_t>& senders) {
                return std::find(senders.begin(), senders.end(), info.publication_handle) != senders.end();
            };
            if (!info.valid_data) {
                const auto known = senders_.find(info.instance_handle);
                if (known == senders_.end()) {
                    return false;  // nothing was taken of it: nothing to end
                }
                if (!wrote(known->second)) {
                    forged(origin->partitions, "ending an instance it never wrote");
                    return false;
                }
                return true;
            }
            const auto rightful = rightful_partitions(sample);
            if (!is_rightful(origin->partitions, rightful, writers.default_trusted())) {
                forged(origin->partitions, "claiming to come from " + describe(rightful));
                return false;
            }
            auto& senders = senders_[info.instance_handle];
            if (!wrote(senders)) {
                senders.push_back(info.publication_handle);
                if (senders.size() > senders_kept) {
                    senders.erase(senders.begin());
                }
            }
            return true;
        } else {
            return true;  // raw bytes: nothing to read ids from
        }
    }

private:
    static constexpr std::size_t senders_kept = 16;  // per instance: restarted writers come and go

    static std::string describe(const std::vector<std::string>& partitions) {
        std::string text;
        for (const auto& p : partitions) {
            text += (text.empty() ? "" : " or ") + p;
        }
        return text.empty() ? std::string("no identity") : text;
    }

    std::mutex mutex_;
    std::map<fdds::InstanceHandle_t, std::vector<fdds::InstanceHandle_t>> senders_;
};

class WriterListener final : public fdds::DataWriterListener {
public:
    void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override;
    // Fast DDS 2.9.1 crashes on a missed offered deadline without a writer listener.
    void on_offered_deadline_missed(fdds::DataWriter*, const fdds::OfferedDeadlineMissedStatus& s) override;
    void on_liveliness_lost(fdds::DataWriter*, const fdds::LivelinessLostStatus& s) override;

    EndpointStatus status;
};

class ReaderListenerBase : public fdds::DataReaderListener {
public:
    void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& s) override;
    void on_requested_deadline_missed(fdds::DataReader*, const fdds::RequestedDeadlineMissedStatus& s) override;
    void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& s) override;
    void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& s) override;
    void on_sample_rejected(fdds::DataReader*, const fdds::SampleRejectedStatus& s) override;

    // Counts and reports (once per writer) a sample refused by the SourceGuard.
    void report_forged(const fdds::SampleInfo& info, const std::vector<std::string>& partitions,
                       const std::string& why);

    EndpointStatus status;
    std::function<void(const fdds::LivelinessChangedStatus&)> on_liveliness;
    std::function<void(const fdds::RequestedDeadlineMissedStatus&)> on_deadline;
    const WriterDirectory* writers = nullptr;  // null: sources are not checked
    std::string topic;
    bool takes_on_arrival = false;  // on_data_available takes every sample

private:
    std::mutex reported_mutex_;
    std::set<fdds::InstanceHandle_t> reported_;
};

template <class T>
class ReaderListener final : public ReaderListenerBase {
public:
    explicit ReaderListener(std::function<void(const T&, const fdds::SampleInfo&)> on_sample)
        : on_sample_(std::move(on_sample)) {
        takes_on_arrival = static_cast<bool>(on_sample_);
    }

    void on_data_available(fdds::DataReader* reader) override {
        status.update([](EndpointCounters& c) { ++c.data_events; });
        if (!on_sample_) {
            return;
        }
        T sample;
        fdds::SampleInfo info;
        while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
            if (admit(sample, info)) {
                on_sample_(sample, info);
            }
        }
    }

    bool admit(const T& sample, const fdds::SampleInfo& info) {
        if (writers == nullptr) {
            return true;  // the participant does not check sources
        }
        return guard_.admit(sample, info, *writers,
                            [&](const std::vector<std::string>& partitions, const std::string& rightful) {
                                report_forged(info, partitions, rightful);
                            });
    }

private:
    using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;
    std::function<void(const T&, const fdds::SampleInfo&)> on_sample_;
    SourceGuard<T> guard_;
};

// Owns one DataWriter (and its listener, which must outlive it).
struct WriterHandle {
    std::shared_ptr<Participant> participant;
    std::unique_ptr<WriterListener> listener;
    fdds::DataWriter* writer = nullptr;
    std::string topic;
    ~WriterHandle();
};

struct ReaderHandle {
    std::shared_ptr<Participant> participant;
    std::unique_ptr<ReaderListenerBase> listener;
    fdds::DataReader* reader = nullptr;
    fdds::Subscriber* own_subscriber = nullptr;  // a reader with its own partitions
    std::string topic;
    ~ReaderHandle();
};

Result<void> check_return(eprosima::fastrtps::types::ReturnCode_t rc, std::string_view what, std::string_view topic);
Result<void> set_subscriber_partitions(ReaderHandle& handle, const std::vector<std::string>& partitions);

}  // namespace detail

template <class T>
class Writer {
public:
    explicit Writer(std::unique_ptr<detail::WriterHandle> handle) : handle_(std::move(handle)) {}

    Result<void> write(const T& sample) {
        // The two-argument write: the one-argument overload returns bool, not a ReturnCode_t.
        return detail::check_return(handle_->writer->write(const_cast<T*>(&sample), fdds::HANDLE_NIL), "write",
                                    handle_->topic);
    }

    // Disposes the instance whose key fields `key` carries (other fields ignored).
    Result<void> dispose(const T& key) {
        return detail::check_return(handle_->writer->dispose(const_cast<T*>(&key), fdds::HANDLE_NIL), "dispose",
                                    handle_->topic);
    }

    bool wait_for_matched(int count, std::chrono::milliseconds timeout) const {
        return handle_->listener->status.wait([count](const EndpointCounters& c) { return c.matched >= count; },
                                              timeout);
    }

    Result<void> wait_for_acknowledgments(std::chrono::milliseconds timeout) {
        const auto seconds = std::chrono::duration<double>(timeout).count();
        return detail::check_return(handle_->writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(seconds)),
                                    "wait_for_acknowledgments", handle_->topic);
    }

    EndpointCounters counters() const { return handle_->listener->status.snapshot(); }
    const std::string& topic() const { return handle_->topic; }
    fdds::DataWriter* native() const { return handle_->writer; }

private:
    std::unique_ptr<detail::WriterHandle> handle_;
};

template <class T>
class Reader {
public:
    struct Received {
        T data;
        fdds::SampleInfo info;
    };

    explicit Reader(std::unique_ptr<detail::ReaderHandle> handle) : handle_(std::move(handle)) {}

    // Takes up to max_samples waiting samples (for readers without on_sample).
    std::vector<Received> take(std::size_t max_samples = 256) {
        auto& listener = static_cast<detail::ReaderListener<T>&>(*handle_->listener);
        std::vector<Received> taken;
        Received next;
        while (taken.size() < max_samples && handle_->reader->take_next_sample(&next.data, &next.info) ==
                                                 eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
            if (listener.admit(next.data, next.info)) {
                taken.push_back(next);
            }
        }
        return taken;
    }

    // Only for a reader created with its own partitions (ReaderOptions::partitions).
    Result<void> set_partitions(const std::vector<std::string>& partitions) {
        return detail::set_subscriber_partitions(*handle_, partitions);
    }

    // Waits until unread samples are there; false on timeout.
    bool wait_for_data(std::chrono::milliseconds timeout) const {
        const std::uint64_t seen = handle_->listener->status.snapshot().data_events;
        if (handle_->reader->get_unread_count() > 0) {
            return true;
        }
        handle_->listener->status.wait([seen](const EndpointCounters& c) { return c.data_events > seen; }, timeout);
        return handle_->reader->get_unread_count() > 0;
    }

    bool wait_for_matched(int count, std::chrono::milliseconds timeout) const {
        return handle_->listener->status.wait([count](const EndpointCounters& c) { return c.matched >= count; },
                                              timeout);
    }

    EndpointCounters counters() const { return handle_->listener->status.snapshot(); }
    // Samples the type support refused before the application saw them (see checked_type.hpp).
    std::uint64_t refused_samples() const {
        const auto* checked = dynamic_cast<const CheckedPubSubType<T>*>(handle_->reader->type().get());
        return checked == nullptr ? 0 : checked->rejected();
    }
    const std::string& topic() const { return handle_->topic; }
    fdds::DataReader* native() const { return handle_->reader; }

private:
    std::unique_ptr<detail::ReaderHandle> handle_;
};

class Participant : public std::enable_shared_from_this<Participant> {
public:
    static Result<std::shared_ptr<Participant>> create(const ParticipantOptions& options);
    ~Participant();
    Participant(const Participant&) = delete;
    Participant& operator=(const Participant&) = delete;

    template <class T>
    Result<Writer<T>> create_writer(const WriterOptions& options = {}) {
        auto topic = find_or_create_topic(std::string(TopicTraits<T>::name), [] { return new CheckedPubSubType<T>(); });
        if (!topic) {
            return topic.error();
        }
        auto handle = create_writer_handle(topic.value(), TopicTraits<T>::profile, options);
        if (!handle) {
            return handle.error();
        }
        return Writer<T>(std::move(handle).value());
    }

    template <class T>
    Result<Reader<T>> create_reader(ReaderOptions<T> options = {}) {
        auto topic = find_or_create_topic(std::string(TopicTraits<T>::name), [] { return new CheckedPubSubType<T>(); });
        if (!topic) {
            return topic.error();
        }
        auto listener = std::make_unique<detail::ReaderListener<T>>(std::move(options.on_sample));
        listener->on_liveliness = std::move(options.on_liveliness_changed);
        listener->on_deadline = std::move(options.on_deadline_missed);
        auto handle = create_reader_handle(topic.value(), TopicTraits<T>::profile, options.profile, options.partitions,
                                           options.adjust_qos, std::move(listener));
        if (!handle) {
            return handle.error();
        }
        return Reader<T>(std::move(handle).value());
    }

    // T's topic read as serialized bytes (RawPubSubType), with T's reader QoS.
    // A participant reads a topic either decoded or raw, not both.
    template <class T>
    Result<Reader<RawSample>> create_raw_reader(ReaderOptions<RawSample> options) {
        auto topic = find_or_create_topic(std::string(TopicTraits<T>::name), [] { return new RawPubSubType<T>(); });
        if (!topic) {
            return topic.error();
        }
        auto listener = std::make_unique<detail::ReaderListener<RawSample>>(std::move(options.on_sample));
        auto handle = create_reader_handle(topic.value(), TopicTraits<T>::profile, options.profile, options.partitions,
                                           options.adjust_qos, std::move(listener));
        if (!handle) {
            return handle.error();
        }
        return Reader<RawSample>(std::move(handle).value());
    }

    // The QoS T's writers use (its "<profile>.writer" in config/qos.xml): what a recorder can ask for.
    template <class T>
    Result<fdds::DataWriterQos> writer_profile_qos() const {
        return writer_profile_qos(TopicTraits<T>::profile);
    }
    Result<fdds::DataWriterQos> writer_profile_qos(std::string_view topic_profile) const;

    fdds::DomainParticipant* native() const { return participant_; }
    int domain_id() const { return domain_id_; }
    const std::string& name() const { return name_; }
    const std::string& writes_in() const { return writes_in_; }
    // Set once another participant is found writing in this exclusive one's partition.
    std::optional<IdentityConflict> identity_conflict() const;
    // Its participant lease (dds::participant_lease of its profile).
    std::chrono::nanoseconds lease() const;

private:
    Participant();

    Result<fdds::Topic*> find_or_create_topic(const std::string& name,
                                              const std::function<fdds::TopicDataType*()>& make_type);
    Result<std::unique_ptr<detail::WriterHandle>> create_writer_handle(fdds::Topic* topic,
                                                                       std::string_view default_profile,
                                                                       const WriterOptions& options);
    Result<std::unique_ptr<detail::ReaderHandle>> create_reader_handle(
        fdds::Topic* topic, std::string_view default_profile, const std::string& profile,
        const std::vector<std::string>& partitions, const std::function<void(fdds::DataReaderQos&)>& adjust_qos,
        std::unique_ptr<detail::ReaderListenerBase> listener);

    friend struct detail::WriterHandle;
    friend struct detail::ReaderHandle;
    friend Result<void> detail::set_subscriber_partitions(detail::ReaderHandle&, const std::vector<std::string>&);
    class DiscoveryListener;

    std::mutex mutex_;
    std::unique_ptr<DiscoveryListener> discovery_;
    detail::WriterDirectory writers_;
    std::string writes_in_;
    bool check_sources_ = true;
    fdds::DomainParticipant* participant_ = nullptr;
    fdds::Publisher* publisher_ = nullptr;
    fdds::Subscriber* subscriber_ = nullptr;
    std::map<std::string, fdds::Topic*, std::less<>> topics_;
    int domain_id_ = 0;
    std::string name_;
};

}  // namespace armada::dds
