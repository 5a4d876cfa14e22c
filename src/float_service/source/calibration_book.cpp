#include "armada/float_service/calibration_book.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>

#include "armada/common/durable_file.hpp"

namespace armada::float_service {

namespace fc = float_core;

Result<std::unique_ptr<CalibrationBook>> CalibrationBook::open(std::string path, double delta_initial,
                                                               double delta_step, bool frozen) {
    const std::string previous = fc::CalibrationStore::previous_path(path);
    std::error_code error;
    if (!std::filesystem::exists(path, error) && std::filesystem::exists(previous, error)) {
        // A torn file set aside before the recovered calibration was saved again.
        spdlog::warn("{} is missing: starting from the previous calibration {}", path, previous);
        return open_previous(std::move(path), previous, delta_initial, delta_step, frozen);
    }
    auto store = fc::CalibrationStore::load(path);
    if (!store && !frozen) {
        if (!std::filesystem::exists(previous, error)) {
            return store.error();
        }
        auto older = fc::CalibrationStore::load(previous);
        if (!older) {
            return Error{fmt::format("{}\nand the previous generation is unreadable too: {}", store.error().message,
                                     older.error().message)};
        }
        // Aside, so that the next save does not make it the previous generation.
        const std::string torn = path + ".torn";
        std::filesystem::rename(path, torn, error);
        (void)sync_directory(std::filesystem::path(path).parent_path().string());
        if (error) {
            return Error{
                fmt::format("{}\n(cannot move it aside to {}: {})", store.error().message, torn, error.message())};
        }
        spdlog::error("{}\nstarting from the previous calibration {}; the unreadable file is kept as {}",
                      store.error().message, previous, torn);
        return open_previous(std::move(path), previous, delta_initial, delta_step, frozen);
    }
    if (!store) {
        return store.error();
    }
    return std::unique_ptr<CalibrationBook>(
        new CalibrationBook(std::move(path), std::move(store).value(), delta_initial, delta_step, frozen));
}

Result<std::unique_ptr<CalibrationBook>> CalibrationBook::open_previous(std::string path, const std::string& previous,
                                                                        double delta_initial, double delta_step,
                                                                        bool frozen) {
    auto older = fc::CalibrationStore::load(previous);
    if (!older) {
        return older.error();
    }
    // Saved as the newest again at once: a restart before the next verdict starts from it too.
    auto book = std::unique_ptr<CalibrationBook>(
        new CalibrationBook(std::move(path), std::move(older).value(), delta_initial, delta_step, frozen));
    if (!frozen) {
        // As after any change: a failed save (a full disk) is logged and retried with the next.
        std::lock_guard lock(book->mutex_);
        book->save_locked();
    }
    return book;
}

CalibrationBook::CalibrationBook(std::string path, fc::CalibrationStore store, double delta_initial, double delta_step,
                                 bool frozen)
    : path_(std::move(path)),
      delta_initial_(delta_initial),
      delta_step_(delta_step),
      frozen_(frozen),
      store_(std::move(store)) {}

void CalibrationBook::set_on_change(OnChange on_change) {
    std::lock_guard lock(mutex_);
    on_change_ = std::move(on_change);
}

std::optional<double> CalibrationBook::threshold(const fc::CalibrationKey& key, const std::string& inherit_from) {
    std::lock_guard lock(mutex_);
    if (const fc::Calibration* known = store_.find(key)) {
        return known->threshold();
    }
    const fc::Calibration& created = store_.get(key, delta_initial_, inherit_from);
    if (!created.inherited_from().empty()) {
        spdlog::info(
            "calibration of task '{}' version '{}' detector '{}' starts from version "
            "'{}' ({} successful episodes)",
            key.task, key.policy_version, key.detector, created.inherited_from(), created.successes().size());
        save_locked();
    }
    if (!created.threshold()) {
        spdlog::warn(
            "task '{}' version '{}' detector '{}': no successful episode calibrated yet, "
            "so no threshold and no alerts; indices are still published",
            key.task, key.policy_version, key.detector);
    }
    if (on_change_) {
        on_change_(key, created);
    }
    return created.threshold();
}

bool CalibrationBook::apply(const std::string& event_key, const std::vector<CalibrationUpdate>& updates) {
    std::lock_guard lock(mutex_);
    if (frozen_ || store_.applied(event_key)) {
        return false;
    }
    store_.mark_applied(event_key);
    for (const auto& update : updates) {
        fc::Calibration& calibration = store_.get(update.key, delta_initial_);
        switch (update.change) {
            case CalibrationChange::add_success: calibration.add_success(update.final_index); break;
            case CalibrationChange::false_alarm: calibration.false_alarm(delta_step_); break;
            case CalibrationChange::missed_failure: calibration.missed_failure(delta_step_); break;
        }
    }
    save_locked();
    for (const auto& update : updates) {
        if (on_change_) {
            on_change_(update.key, *store_.find(update.key));
        }
    }
    return true;
}

void CalibrationBook::save_locked() {
    auto saved = store_.save(path_);
    if (saved) {
        if (!save_error_.empty()) {
            spdlog::info("calibration saved to {} again", path_);
        }
        save_error_.clear();
        return;
    }
    if (save_error_ != saved.error().message) {
        spdlog::error("{}; the calibration stays in memory and is saved with the next change", saved.error().message);
    }
    save_error_ = saved.error().message;
}

std::vector<std::pair<fc::CalibrationKey, fc::Calibration>> CalibrationBook::snapshot() const {
    std::lock_guard lock(mutex_);
    return {store_.all().begin(), store_.all().end()};
}

std::string CalibrationBook::save_error() const {
    std::lock_guard lock(mutex_);
    return save_error_;
}

}  // namespace armada::float_service
