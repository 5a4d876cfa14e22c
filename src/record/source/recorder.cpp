#include "armada/record/recorder.hpp"

#include <fmt/chrono.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <mutex>
#include <thread>

#include "armada/common/clock.hpp"
#include "armada/dds/cdr.hpp"
#include "armada/dds/participant.hpp"
#include "armada/mcap/mcap.hpp"
#include "armada/messages/schemas.hpp"
#include "armada/record/foxglove_views.hpp"
#include "armada/record/retention.hpp"

namespace armada::record {

namespace fdds = eprosima::fastdds::dds;

namespace {

constexpr std::size_t queue_bytes_max = 512u << 20;  // beyond this, arriving samples are dropped and counted
constexpr auto retry_after = std::chrono::seconds(5);
constexpr auto retention_period = std::chrono::seconds(30);

struct Entry {
    std::size_t channel;
    std::uint64_t log_time;
    std::uint64_t publish_time;
    std::vector<std::uint8_t> bytes;
};

struct Topic {
    std::string name;
    std::string type_name;
    std::uint32_t sequence = 0;
};

std::uint64_t to_ns(const eprosima::fastrtps::rtps::Time_t& t) {
    return static_cast<std::uint64_t>(t.seconds()) * 1'000'000'000ULL + t.nanosec();
}

}  // namespace

class Recorder::Impl {
public:
    explicit Impl(const config::RecordConfig& config) : config_(config) {}

    Result<void> start();
    RecorderSummary stop();
    RecorderSummary summary() const {
        std::lock_guard lock(mutex_);
        return summary_;
    }
    const LoopWatch& loops() const { return loops_; }

private:
    template <class T>
    Result<void> subscribe();
    void on_sample(std::size_t channel, const dds::RawSample& sample, const fdds::SampleInfo& info);
    void write_loop();
    void write_views(const Entry& entry);
    // A chunk that has waited max_age is written even if not full.
    void write_aged_chunk(std::chrono::steady_clock::duration max_age);
    bool open_file();
    void close_file();
    void enforce_retention();
    void fail(const std::string& message);

    config::RecordConfig config_;
    std::shared_ptr<dds::Participant> participant_;
    std::vector<Topic> topics_;
    std::vector<dds::Reader<dds::RawSample>> readers_;

    mutable std::mutex mutex_;
    std::condition_variable wakeup_;
    std::deque<Entry> queue_;
    std::size_t queued_bytes_ = 0;
    bool stopping_ = false;
    RecorderSummary summary_;

    LoopWatch loops_;
    std::size_t watched_ = loops_.add("writer");
    // The writer thread's.
    std::thread writer_thread_;
    std::optional<mcap::Writer> file_;
    std::vector<std::uint16_t> channel_ids_;
    std::optional<std::size_t> observation_channel_;  // in topics_, when views are written
    std::optional<FoxgloveViews> views_;              // the open file's
    ViewSequences view_sequences_;                    // across files
    std::chrono::steady_clock::time_point file_opened_;
    std::optional<std::chrono::steady_clock::time_point> failed_at_;
    std::chrono::steady_clock::time_point retention_checked_;
    std::optional<std::chrono::steady_clock::time_point> chunk_pending_since_;
    std::string open_path_;
    int file_number_ = 0;
};

template <class T>
Result<void> Recorder::Impl::subscribe() {
    const std::string name(dds::TopicTraits<T>::name);
    if (!config_.topics.empty() &&
        std::find(config_.topics.begin(), config_.topics.end(), name) == config_.topics.end()) {
        return success();
    }
    const std::size_t channel = topics_.size();
    topics_.push_back({name, typename dds::TopicTraits<T>::PubSubType().getName(), 0});
    if constexpr (std::is_same_v<T, msg::Observation>) {
        if (config_.foxglove_views) observation_channel_ = channel;
    }
    dds::ReaderOptions<dds::RawSample> options;
    // Keep-last-1 topics (camera frames) would lose a frame whenever a newer one
    // arrives before the listener took the last: the recorder keeps more.
    // Ask for what the writers offer: viewers read camera frames best effort,
    // the recorder reliably, so frames the shared-memory transport drops in a
    // burst are sent again (the writers keep the last few per robot).
    auto offered = participant_->writer_profile_qos<T>();
    if (!offered) {
        return offered.error();
    }
    const auto reliability = offered->reliability().kind;
    options.adjust_qos = [reliability](fdds::DataReaderQos& qos) {
        qos.reliability().kind = reliability;
        constexpr std::int32_t recorder_depth = 64;
        if (qos.history().kind == fdds::KEEP_LAST_HISTORY_QOS && qos.history().depth < recorder_depth) {
            qos.history().depth = recorder_depth;
            qos.resource_limits().max_samples_per_instance = recorder_depth;
            qos.resource_limits().max_samples =
                std::max(qos.resource_limits().max_samples, recorder_depth * qos.resource_limits().max_instances);
        }
    };
    options.on_sample = [this, channel](const dds::RawSample& s, const fdds::SampleInfo& info) {
        if (info.valid_data) {
            on_sample(channel, s, info);
        }
    };
    auto reader = participant_->create_raw_reader<T>(std::move(options));
    if (!reader) {
        return reader.error();
    }
    readers_.push_back(std::move(reader).value());
    return success();
}

Result<void> Recorder::Impl::start() {
    for (const auto& topic : config_.topics) {
        const auto& catalogue = dds::topic_catalogue();
        if (std::none_of(catalogue.begin(), catalogue.end(), [&](const auto& t) { return t.name == topic; })) {
            return config_error(fmt::format("topics: '{}' is not an armada topic (`armada topics` lists them)", topic));
        }
    }
    std::error_code error;
    std::filesystem::create_directories(config_.output_dir, error);
    auto participant = dds::Participant::create({.domain_id = config_.common.dds.domain_id,
                                                 .profile = config_.common.dds.profile,
                                                 .name = "armada record",
                                                 .writes_in = std::string(dds::record_partition)});
    if (!participant) {
        return participant.error();
    }
    participant_ = std::move(participant).value();
    // Every topic first: the writer thread opens the file with all channels.
    // Samples arriving meanwhile (durable histories) wait in the queue.
    Result<void> subscribed = success();
    dds::for_each_topic_type([&]<class T>() {
        if (subscribed) {
            subscribed = subscribe<T>();
        }
    });
    if (!subscribed) {
        return subscribed;
    }
    writer_thread_ = std::thread([this] { write_loop(); });
    return success();
}

void Recorder::Impl::on_sample(std::size_t channel, const dds::RawSample& sample, const fdds::SampleInfo& info) {
    {
        std::lock_guard lock(mutex_);
        if (queued_bytes_ + sample.bytes.size() > queue_bytes_max) {
            ++summary_.dropped_queue_full;
            return;
        }
        queued_bytes_ += sample.bytes.size();
        queue_.push_back({channel, static_cast<std::uint64_t>(now_ns()), to_ns(info.source_timestamp), sample.bytes});
    }
    wakeup_.notify_one();
}

void Recorder::Impl::fail(const std::string& message) {
    spdlog::error(
        "{} (the recorder keeps running; what was written so far stays readable; trying a new file "
        "in 5 s)",
        message);
    {
        std::lock_guard lock(mutex_);
        summary_.last_error = message;
    }
    views_.reset();
    file_.reset();  // its destructor closes what it can
    failed_at_ = std::chrono::steady_clock::now();
}

bool Recorder::Impl::open_file() {
    const auto stamp = fmt::format("{:%Y%m%dT%H%M%S}", fmt::gmtime(std::time(nullptr)));
    const std::string path =
        (std::filesystem::path(config_.output_dir) / fmt::format("armada_{}_{}.mcap", stamp, file_number_++)).string();
    mcap::WriterOptions options;
    options.compression =
        config_.compression == config::Compression::zstd ? mcap::Compression::zstd : mcap::Compression::none;
    options.chunk_size = static_cast<std::size_t>(config_.chunk_size_kb) * 1024;
    auto opened = mcap::Writer::open(path, options);
    if (!opened) {
        fail(opened.error().message);
        return false;
    }
    file_.emplace(std::move(opened).value());
    open_path_ = path;
    channel_ids_.clear();
    for (const auto& topic : topics_) {
        auto schema = file_->add_schema(topic.type_name, "omgidl", messages::schema_text(topic.type_name));
        auto channel =
            schema ? file_->add_channel(topic.name, schema.value(), "cdr") : Result<std::uint16_t>(schema.error());
        if (!channel) {
            fail(channel.error().message);
            return false;
        }
        channel_ids_.push_back(channel.value());
    }
    if (observation_channel_) views_.emplace(*file_, view_sequences_);
    file_opened_ = std::chrono::steady_clock::now();
    failed_at_.reset();
    std::lock_guard lock(mutex_);
    summary_.files.push_back(path);
    spdlog::info("recording {} topic(s) to {}", topics_.size(), path);
    return true;
}

void Recorder::Impl::enforce_retention() {
    retention_checked_ = std::chrono::steady_clock::now();
    const RetentionLimits limits{static_cast<std::uint64_t>(config_.retention_max_total_mb) << 20,
                                 static_cast<std::uint64_t>(config_.retention_min_free_mb) << 20,
                                 config_.retention_max_age_days};
    auto pass = apply_retention(config_.output_dir, limits, file_ ? open_path_ : std::string());
    for (const auto& removed : pass.removed) {
        spdlog::info("retention: removed {} ({} MiB): {}", removed.path, removed.bytes >> 20, removed.reason);
    }
    for (const auto& problem : pass.errors) {
        spdlog::error("retention: {}", problem);
    }
    std::lock_guard lock(mutex_);
    for (auto& removed : pass.removed) {
        summary_.removed.push_back(std::move(removed.path));
    }
    if (!pass.errors.empty()) {
        summary_.last_error = pass.errors.back();
    }
}

void Recorder::Impl::close_file() {
    if (!file_) {
        return;
    }
    if (auto closed = file_->close(); !closed) {
        spdlog::error("{}", closed.error().message);
    }
    views_.reset();
    file_.reset();
}

void Recorder::Impl::write_loop() {
    const auto rotate_bytes = static_cast<std::uint64_t>(config_.rotate_size_mb) << 20;
    const auto rotate_after = std::chrono::minutes(config_.rotate_minutes);
    const auto chunk_max_age = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(config_.chunk_max_age_s));
    // Idle, the loop looks at the open chunk four times per max age: it is written at most a quarter late.
    const auto wake_every = std::min<std::chrono::steady_clock::duration>(std::chrono::seconds(1), chunk_max_age / 4);
    while (true) {
        loops_.beat(watched_);
        std::deque<Entry> batch;
        {
            std::unique_lock lock(mutex_);
            wakeup_.wait_for(lock, wake_every, [&] { return stopping_ || !queue_.empty(); });
            batch.swap(queue_);
            queued_bytes_ = 0;
            if (batch.empty() && stopping_) {
                break;
            }
        }
        const auto now = std::chrono::steady_clock::now();
        if (file_ && ((rotate_bytes > 0 && file_->bytes_written() >= rotate_bytes) ||
                      (config_.rotate_minutes > 0 && now - file_opened_ >= rotate_after))) {
            close_file();
        }
        if (!file_ && (!failed_at_ || now - *failed_at_ >= retry_after) && !topics_.empty()) {
            enforce_retention();  // room first: a full disk may be why the last file failed
            open_file();
        } else if (now - retention_checked_ >= retention_period) {
            enforce_retention();
        }
        for (auto& entry : batch) {
            loops_.beat(watched_);  // a long backlog is progress, not a stall
            if (!file_) {
                std::lock_guard lock(mutex_);
                ++summary_.dropped_write_failed;
                continue;
            }
            Topic& topic = topics_[entry.channel];
            auto written = file_->write(channel_ids_[entry.channel], ++topic.sequence, entry.log_time,
                                        entry.publish_time, entry.bytes.data(), entry.bytes.size());
            if (!written) {
                fail(written.error().message);
                std::lock_guard lock(mutex_);
                ++summary_.dropped_write_failed;
                continue;
            }
            {
                std::lock_guard lock(mutex_);
                ++summary_.messages[topic.name];
                summary_.bytes += entry.bytes.size();
            }
            if (entry.channel == observation_channel_) write_views(entry);
        }
        write_aged_chunk(chunk_max_age);
    }
    close_file();
}

void Recorder::Impl::write_aged_chunk(std::chrono::steady_clock::duration max_age) {
    if (!file_ || file_->pending_bytes() == 0) {
        chunk_pending_since_.reset();
        return;
    }
    const auto now = std::chrono::steady_clock::now();
    if (!chunk_pending_since_) chunk_pending_since_ = now;
    if (now - *chunk_pending_since_ < max_age) {
        return;
    }
    chunk_pending_since_.reset();
    if (auto written = file_->write_pending_chunk(); !written) {
        fail(written.error().message);
    }
}

void Recorder::Impl::write_views(const Entry& entry) {
    msg::Observation observation;
    if (!dds::decode_cdr(entry.bytes.data(), entry.bytes.size(), observation)) {
        std::lock_guard lock(mutex_);
        ++summary_.views_skipped;  // the raw sample is in the file; it only has no views
        return;
    }
    FoxgloveViews::Written written;
    auto done = views_->write(observation, entry.log_time, written);
    {
        std::lock_guard lock(mutex_);
        for (const auto& [topic, n] : written.messages) summary_.messages[topic] += n;
        summary_.bytes += written.bytes;
        summary_.views_skipped += written.skipped ? 1 : 0;
        summary_.dropped_write_failed += done ? 0 : 1;
    }
    if (!done) fail(done.error().message);
}

RecorderSummary Recorder::Impl::stop() {
    readers_.clear();
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
    }
    wakeup_.notify_one();
    if (writer_thread_.joinable()) {
        writer_thread_.join();
    }
    return summary();
}

Result<std::unique_ptr<Recorder>> Recorder::start(const config::RecordConfig& config) {
    auto impl = std::make_unique<Impl>(config);
    if (auto started = impl->start(); !started) {
        impl->stop();
        return started.error();
    }
    return std::unique_ptr<Recorder>(new Recorder(std::move(impl)));
}

Recorder::Recorder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Recorder::~Recorder() {
    impl_->stop();
}
RecorderSummary Recorder::stop() {
    return impl_->stop();
}
RecorderSummary Recorder::summary() const {
    return impl_->summary();
}
const LoopWatch& Recorder::loops() const {
    return impl_->loops();
}

}  // namespace armada::record
