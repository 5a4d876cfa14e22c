#include "armada/float_core/calibration.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "armada/common/durable_file.hpp"
#include "armada/config/yaml_reader.hpp"

namespace armada::float_core {

std::optional<double> Calibration::threshold() const {
    if (successes_.empty()) {
        return std::nullopt;
    }
    return percentile(successes_, 100.0 - delta_);
}

void Calibration::set_delta(double delta) {
    delta_ = std::clamp(delta, 0.0, 100.0);
}

Calibration& CalibrationStore::get(const CalibrationKey& key, double initial_delta, const std::string& inherit_from) {
    if (auto found = calibrations_.find(key); found != calibrations_.end()) {
        return found->second;
    }
    Calibration calibration(initial_delta);
    if (!inherit_from.empty()) {
        if (const Calibration* previous = find({key.task, inherit_from, key.detector})) {
            calibration = *previous;
            calibration.set_inherited_from(inherit_from);
        }
    }
    return calibrations_.emplace(key, std::move(calibration)).first->second;
}

bool CalibrationStore::applied(const std::string& event_key) const {
    return std::find(applied_events_.begin(), applied_events_.end(), event_key) != applied_events_.end();
}

void CalibrationStore::mark_applied(std::string event_key) {
    applied_events_.push_back(std::move(event_key));
    while (applied_events_.size() > applied_events_kept) {
        applied_events_.pop_front();
    }
}

const Calibration* CalibrationStore::find(const CalibrationKey& key) const {
    const auto found = calibrations_.find(key);
    return found == calibrations_.end() ? nullptr : &found->second;
}

Result<CalibrationStore> CalibrationStore::load(const std::string& path) {
    CalibrationStore store;
    std::error_code error;
    if (!std::filesystem::exists(path, error)) {
        return store;
    }
    config::Issues issues;
    auto root = config::MapReader::open_file(path, issues);
    if (!root) {
        return Error{issues.to_string()};
    }
    (void)root->required<std::string>("format", config::one_of({"armada-float-calibration"}));
    const int version = root->required<int>("version");
    if (issues.empty() && version != format_version) {
        root->report("version", fmt::format("unsupported calibration format version {} (this "
                                            "armada reads version {})",
                                            version, format_version));
    }
    for (auto& entry : root->map_list("calibrations")) {
        CalibrationKey key;
        key.task = entry.required<std::string>("task", config::identifier());
        key.policy_version = entry.required<std::string>("policy_version", config::identifier());
        key.detector = entry.optional<std::string>("detector", "float", config::identifier());
        Calibration calibration(entry.required<double>("delta", config::in_range(0.0, 100.0)));
        calibration.set_inherited_from(entry.optional<std::string>("inherited_from", ""));
        std::vector<double> successes;
        for (const auto& text : entry.string_list("successes", {})) {
            try {
                successes.push_back(std::stod(text));
            } catch (const std::exception&) {
                entry.report("successes", fmt::format("'{}' is not a number", text));
            }
        }
        calibration.set_successes(std::move(successes));
        entry.finish();
        store.calibrations_.emplace(std::move(key), std::move(calibration));
    }
    const auto events = root->string_list("applied_events", {});
    for (const auto& event : events) {
        store.mark_applied(event);
    }
    if (root->has("counts")) {
        auto counts = root->map("counts");
        const auto calibrations = counts.required<int>("calibrations", config::in_range(0, 1 << 30));
        const auto applied = counts.required<int>("applied_events", config::in_range(0, 1 << 30));
        counts.finish();
        if (issues.empty() && (static_cast<std::size_t>(calibrations) != store.calibrations_.size() ||
                               static_cast<std::size_t>(applied) != events.size())) {
            root->report("counts", fmt::format("the file holds {} calibration(s) and {} applied event(s) of the {} "
                                               "and {} it was saved with: it is cut short",
                                               store.calibrations_.size(), events.size(), calibrations, applied));
        }
    }
    root->finish();
    if (!issues.empty()) {
        return Error{issues.to_string()};
    }
    return store;
}

Result<void> CalibrationStore::save(const std::string& path) const {
    YAML::Emitter out;
    // The counts let a reader tell a file cut at a line end from a whole one.
    out << YAML::BeginMap << YAML::Key << "format" << YAML::Value << "armada-float-calibration" << YAML::Key
        << "version" << YAML::Value << format_version << YAML::Key << "counts" << YAML::Value << YAML::Flow
        << YAML::BeginMap << YAML::Key << "calibrations" << YAML::Value << calibrations_.size() << YAML::Key
        << "applied_events" << YAML::Value << applied_events_.size() << YAML::EndMap << YAML::Key << "calibrations"
        << YAML::Value << YAML::BeginSeq;
    out.SetDoublePrecision(17);
    for (const auto& [key, calibration] : calibrations_) {
        out << YAML::BeginMap << YAML::Key << "task" << YAML::Value << key.task << YAML::Key << "policy_version"
            << YAML::Value << key.policy_version << YAML::Key << "detector" << YAML::Value << key.detector << YAML::Key
            << "delta" << YAML::Value << calibration.delta() << YAML::Key << "inherited_from" << YAML::Value
            << calibration.inherited_from() << YAML::Key << "successes" << YAML::Value << YAML::Flow
            << calibration.successes() << YAML::EndMap;
    }
    out << YAML::EndSeq << YAML::Key << "applied_events" << YAML::Value << YAML::BeginSeq;
    for (const auto& event : applied_events_) {
        out << event;
    }
    out << YAML::EndSeq << YAML::EndMap;
    // The generation being replaced stays as <path>.previous (a hard link, so
    // <path> itself never goes missing): a service whose newest file is
    // unreadable starts from it.
    std::error_code error;
    if (std::filesystem::is_regular_file(path, error)) {
        const std::string previous = previous_path(path);
        const std::string link = previous + ".tmp";
        std::filesystem::remove(link, error);
        std::filesystem::create_hard_link(path, link, error);
        if (!error) {
            std::filesystem::rename(link, previous, error);
        }
        if (error) {
            std::filesystem::remove(link, error);
        }
    }
    if (auto written = write_file_durably(path, std::string(out.c_str()) + '\n'); !written) {
        return Error{fmt::format("cannot save the calibration: {}", written.error().message)};
    }
    return success();
}

std::string CalibrationStore::previous_path(const std::string& path) {
    return path + ".previous";
}

}  // namespace armada::float_core
