#include "armada/record/retention.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "armada/common/durable_file.hpp"

namespace armada::record {

namespace fs = std::filesystem;

namespace {

struct Candidate {
    fs::path path;
    std::uint64_t bytes;
    fs::file_time_type modified;
};

bool recorder_named(const fs::path& path) {
    const std::string name = path.filename().string();
    return name.starts_with("armada_") && path.extension() == ".mcap";
}

}  // namespace

RetentionPass apply_retention(const std::string& folder, const RetentionLimits& limits, const std::string& open_file) {
    RetentionPass pass;
    std::error_code error;
    std::vector<Candidate> candidates;
    std::uint64_t total = 0;
    for (const auto& entry : fs::directory_iterator(folder, error)) {
        std::error_code entry_error;
        if (!recorder_named(entry.path()) || !fs::is_regular_file(entry.symlink_status(entry_error))) {
            continue;
        }
        const std::uint64_t bytes = entry.file_size(entry_error);
        if (entry_error) {
            continue;
        }
        total += bytes;
        if (!open_file.empty() && fs::equivalent(entry.path(), open_file, entry_error)) {
            continue;
        }
        candidates.push_back({entry.path(), bytes, entry.last_write_time(entry_error)});
    }
    if (error) {
        pass.errors.push_back(fmt::format("{}: cannot list the recordings: {}", folder, error.message()));
        return pass;
    }
    std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
        return a.modified != b.modified ? a.modified < b.modified : a.path < b.path;
    });
    const auto free_bytes = [&]() -> std::uint64_t {
        std::error_code space_error;
        const auto space = fs::space(folder, space_error);
        return space_error ? UINT64_MAX : space.available;
    };
    const auto oldest_allowed = fs::file_time_type::clock::now() - std::chrono::hours(24) * limits.max_age_days;
    for (const auto& candidate : candidates) {
        std::string reason;
        if (limits.max_total_bytes > 0 && total > limits.max_total_bytes) {
            reason = fmt::format("the recordings take {} MiB, more than retention.max_total_mb {}", total >> 20,
                                 limits.max_total_bytes >> 20);
        } else if (limits.min_free_bytes > 0 && free_bytes() < limits.min_free_bytes) {
            reason = fmt::format("less than retention.min_free_mb {} free", limits.min_free_bytes >> 20);
        } else if (limits.max_age_days > 0 && candidate.modified < oldest_allowed) {
            reason = fmt::format("older than retention.max_age_days {}", limits.max_age_days);
        } else {
            // Oldest first: when this one stays, every later one does.
            break;
        }
        std::error_code remove_error;
        fs::remove(candidate.path, remove_error);
        if (remove_error) {
            pass.errors.push_back(
                fmt::format("{}: cannot remove it ({}): {}", candidate.path.string(), reason, remove_error.message()));
            continue;
        }
        total -= candidate.bytes;
        pass.removed.push_back({candidate.path.string(), candidate.bytes, std::move(reason)});
    }
    if (!pass.removed.empty()) {
        (void)sync_directory(folder);
    }
    return pass;
}

}  // namespace armada::record
