#include "armada/robot/episode_journal.hpp"

#include <spdlog/spdlog.h>

#include "armada/messages/episodes.hpp"

namespace armada::robot {

void EpisodeJournal::report(const Result<void>& result) {
    if (result) {
        return;
    }
    ++errors_;
    if (problem_ != result.error().message) {
        spdlog::error("robot '{}': episode store: {} (the robot keeps running; steps are not stored)", robot_id_,
                      result.error().message);
        problem_ = result.error().message;
    }
}

void EpisodeJournal::start(std::uint32_t episode, const nlohmann::json& header) {
    writer_.reset();
    ended_writer_.reset();
    if (data_dir_.empty()) {
        return;
    }
    auto writer = episode_store::EpisodeWriter::create(data_dir_, robot_id_, episode, header);
    if (!writer) {
        report(writer.error());
        return;
    }
    writer_.emplace(std::move(writer).value());
}

void EpisodeJournal::append_step(episode_store::StepRecord step, const std::vector<std::uint8_t>& side_jpeg,
                                 const std::vector<std::uint8_t>& wrist_jpeg) {
    if (writer_) {
        stop_on_failure(writer_->append_step(std::move(step), side_jpeg, wrist_jpeg));
    }
}

void EpisodeJournal::event(const nlohmann::json& event) {
    if (writer_) {
        stop_on_failure(writer_->append_event(event));
    }
}

void EpisodeJournal::stop_on_failure(const Result<void>& written) {
    if (written) {
        return;
    }
    // The writer cut the files back to the last whole line: stored, the
    // episode ends there, like one whose node stopped, rather than going on
    // with a hole. The next episode tries again.
    spdlog::warn(
        "robot '{}': the store of episode folder {} stops here; the next episode is stored again when it can be",
        robot_id_, writer_->directory());
    report(written);
    writer_.reset();
}

bool EpisodeJournal::step_embedding(std::uint32_t segment, int step, const std::vector<float>& embedding) {
    auto& writer = writer_ ? writer_ : ended_writer_;
    if (!writer) return false;
    const auto written = writer->append_step_line(
        {{"kind", "embedding"}, {"step", step}, {"segment", segment}, {"embedding", embedding}});
    report(written);
    return written.ok();
}

void EpisodeJournal::finish(const msg::EpisodeRef& ref, const nlohmann::json& summary, bool judged, bool truth_known) {
    unjudged_.reset();
    if (!judged) {
        unjudged_ = Unjudged{ref, writer_ ? writer_->directory() : std::string(), summary, truth_known};
    }
    if (writer_) {
        report(writer_->finish(summary));
        ended_writer_ = std::move(writer_);
        writer_.reset();
    }
}

bool EpisodeJournal::review(const msg::EpisodeEvent& verdict) {
    if (!unjudged_ || !messages::same_episode(verdict.episode(), unjudged_->ref)) {
        return false;
    }
    Unjudged ended = std::move(*unjudged_);
    unjudged_.reset();
    if (!ended.directory.empty()) {
        ended.summary["verdict"] = messages::verdict_name(verdict.verdict());
        ended.summary["verdict_source"] = verdict.source_id().to_string();
        ended.summary["reviewed"] = true;
        report(episode_store::write_episode_summary(ended.directory, ended.summary));
    }
    return true;
}

}  // namespace armada::robot
