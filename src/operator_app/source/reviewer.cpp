#include "armada/operator_app/reviewer.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <deque>
#include <mutex>
#include <set>
#include <thread>
#include <tuple>
#include <vector>

#include "armada/common/clock.hpp"
#include "armada/dds/participant.hpp"
#include "armada/messages/episodes.hpp"
#include "armada/operator_app/judgement.hpp"

namespace armada::operator_app {

namespace fdds = eprosima::fastdds::dds;

namespace {

using EpisodeKey = std::tuple<std::string, std::string, std::string, std::uint32_t>;

EpisodeKey key_of(const std::string& robot, const msg::EpisodeRef& ref) {
    return {robot, ref.task().to_string(), ref.policy_version().to_string(), ref.episode()};
}

// Episodes remembered, oldest forgotten first: far more than run at once.
class RecentEpisodes {
public:
    bool insert(const EpisodeKey& key) {
        if (!keys_.insert(key).second) return false;
        order_.push_back(key);
        if (order_.size() > kept) {
            keys_.erase(order_.front());
            order_.pop_front();
        }
        return true;
    }
    bool contains(const EpisodeKey& key) const { return keys_.contains(key); }

private:
    static constexpr std::size_t kept = 4096;
    std::set<EpisodeKey> keys_;
    std::deque<EpisodeKey> order_;
};

}  // namespace

class Reviewer::Impl {
public:
    explicit Impl(ReviewerOptions options)
        : options_(std::move(options)), judgement_(options_.judgement_error, options_.seed) {}

    Result<void> start() {
        auto participant = dds::Participant::create({.domain_id = options_.dds.domain_id,
                                                     .profile = options_.dds.profile,
                                                     .name = "armada reviewer " + options_.reviewer_id,
                                                     .writes_in = dds::operator_partition(options_.reviewer_id)});
        if (!participant) return participant.error();
        participant_ = std::move(participant).value();
        auto verdicts = participant_->create_writer<msg::EpisodeEvent>();
        if (!verdicts) return verdicts.error();
        verdict_writer_.emplace(std::move(verdicts).value());
        dds::ReaderOptions<msg::FailureAlert> alerts;
        alerts.on_sample = [this](const msg::FailureAlert& a, const fdds::SampleInfo& info) {
            if (!info.valid_data) return;
            std::lock_guard lock(mutex_);
            alerted_.insert(key_of(a.robot_id().to_string(), a.episode()));
        };
        dds::ReaderOptions<msg::EpisodeEvent> events;
        events.on_sample = [this](const msg::EpisodeEvent& e, const fdds::SampleInfo& info) {
            // The robot's own end at the step cap, of an episode that ended while the reviewer
            // watched (a late-joining reviewer does not judge the robots' history again).
            if (!info.valid_data || e.kind() != msg::EVENT_EPISODE_END || e.source_id() != e.robot_id() ||
                e.end_reason() != msg::END_STEP_CAP || e.verdict() != msg::VERDICT_NONE || e.stamp_ns() < started_ns_) {
                return;
            }
            std::lock_guard lock(mutex_);
            ended_.push_back(e);
        };
        auto a = participant_->create_reader<msg::FailureAlert>(std::move(alerts));
        if (!a) return a.error();
        alert_reader_.emplace(std::move(a).value());
        auto b = participant_->create_reader<msg::EpisodeEvent>(std::move(events));
        if (!b) return b.error();
        event_reader_.emplace(std::move(b).value());
        return success();
    }

    void run(const std::function<bool()>& stop) {
        while (!stop()) {
            review_ended();
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        review_ended();  // what came in meanwhile
    }

    ReviewerCounters counters() const {
        std::lock_guard lock(mutex_);
        return counters_;
    }

    void shutdown() {
        event_reader_.reset();
        alert_reader_.reset();
        if (verdict_writer_) (void)verdict_writer_->wait_for_acknowledgments(std::chrono::seconds(2));
    }

private:
    void review_ended() {
        std::vector<msg::EpisodeEvent> ended;
        {
            std::lock_guard lock(mutex_);
            ended.swap(ended_);
        }
        for (const auto& e : ended) review(e);
    }

    void review(const msg::EpisodeEvent& end) {
        const std::string robot = end.robot_id().to_string();
        const EpisodeKey key = key_of(robot, end.episode());
        if (!end.truth().known()) {
            // A robot that cannot tell how it went: a person would have to watch it.
            std::lock_guard lock(mutex_);
            ++counters_.without_truth;
            return;
        }
        bool alerted = false;
        {
            std::lock_guard lock(mutex_);
            if (!reviewed_.insert(key)) return;  // the same end again
            alerted = alerted_.contains(key);
        }
        const msg::Verdict verdict = judgement_.review(end.truth().task_done(), alerted);
        msg::EpisodeEvent v;
        v.robot_id(end.robot_id());
        v.event_id(fmt::format("{}-{}-{}", options_.reviewer_id, now_ns(), ++written_));
        v.episode(end.episode());
        v.kind(msg::EVENT_VERDICT);
        v.verdict(verdict);
        v.step(end.step());
        v.source_id(options_.reviewer_id);
        v.stamp_ns(now_ns());
        if (auto sent = verdict_writer_->write(v); !sent) {
            spdlog::error("reviewer: {}", sent.error().message);
            return;
        }
        spdlog::info("reviewer: robot '{}' episode {} ({}) ended at step {} without a verdict: {}", robot,
                     end.episode().episode(), end.episode().task().to_string(), end.step(),
                     messages::verdict_name(verdict));
        std::lock_guard lock(mutex_);
        ++counters_.reviewed;
        switch (verdict) {
            case msg::VERDICT_SUCCESS: ++counters_.successes; break;
            case msg::VERDICT_FAILURE: ++counters_.failures; break;
            default: ++counters_.missed_failures; break;
        }
    }

    ReviewerOptions options_;
    Judgement judgement_;  // run() thread only
    std::uint64_t written_ = 0;
    std::shared_ptr<dds::Participant> participant_;
    std::optional<dds::Writer<msg::EpisodeEvent>> verdict_writer_;
    std::optional<dds::Reader<msg::FailureAlert>> alert_reader_;
    std::optional<dds::Reader<msg::EpisodeEvent>> event_reader_;
    mutable std::mutex mutex_;
    const std::int64_t started_ns_ = now_ns();
    RecentEpisodes alerted_;
    RecentEpisodes reviewed_;
    std::vector<msg::EpisodeEvent> ended_;
    ReviewerCounters counters_;
};

Result<std::unique_ptr<Reviewer>> Reviewer::start(const ReviewerOptions& options) {
    if (!(options.judgement_error >= 0.0 && options.judgement_error <= 1.0)) {
        return Error{fmt::format("reviewer: judgement error {} is not in [0, 1]", options.judgement_error)};
    }
    auto impl = std::make_unique<Impl>(options);
    if (auto started = impl->start(); !started) {
        impl->shutdown();
        return started.error();
    }
    return std::unique_ptr<Reviewer>(new Reviewer(std::move(impl)));
}

Reviewer::Reviewer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Reviewer::~Reviewer() {
    impl_->shutdown();
}
void Reviewer::run(const std::function<bool()>& stop) {
    impl_->run(stop);
}
ReviewerCounters Reviewer::counters() const {
    return impl_->counters();
}

}  // namespace armada::operator_app
