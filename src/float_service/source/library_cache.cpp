#include "armada/float_service/library_cache.hpp"

#include <fmt/format.h>

#include <filesystem>

namespace armada::float_service {

LibraryCache::LibraryCache(std::vector<config::ExpertLibrarySettings> libraries, std::string library_root)
    : libraries_(std::move(libraries)), library_root_(std::move(library_root)) {}

LibraryLookup LibraryCache::get(const std::string& task, const std::string& policy_version) {
    std::lock_guard lock(mutex_);
    const auto key = std::make_pair(task, policy_version);
    if (auto found = entries_.find(key); found != entries_.end()) {
        return {found->second.library, found->second.inherit_from, found->second.error, false};
    }
    Entry entry;
    std::string path;
    for (const auto& settings : libraries_) {
        if (settings.task == task && settings.policy_version == policy_version) {
            path = settings.path;
            entry.inherit_from = settings.inherit_from;
        }
    }
    if (path.empty() && !library_root_.empty()) {
        const auto candidate = std::filesystem::path(library_root_) / task / policy_version;
        std::error_code error;
        if (std::filesystem::is_directory(candidate, error)) {
            path = candidate.string();
        }
    }
    if (path.empty()) {
        entry.error = fmt::format(
            "no expert library for task '{}' policy version '{}' (add it "
            "under 'libraries' in the configuration{})",
            task, policy_version,
            library_root_.empty() ? "" : fmt::format(" or as {}/{}/{}/", library_root_, task, policy_version));
    } else if (auto loaded = float_core::ExpertLibrary::load(path); !loaded) {
        entry.error = fmt::format("expert library for task '{}' policy version '{}' is unusable: {}", task,
                                  policy_version, loaded.error().message);
    } else {
        entry.library = std::make_shared<const float_core::ExpertLibrary>(std::move(loaded).value());
    }
    const auto& stored = entries_.emplace(key, std::move(entry)).first->second;
    return {stored.library, stored.inherit_from, stored.error, !stored.error.empty()};
}

std::size_t LibraryCache::loaded() const {
    std::lock_guard lock(mutex_);
    std::size_t count = 0;
    for (const auto& [key, entry] : entries_) {
        count += entry.library ? 1 : 0;
    }
    return count;
}

}  // namespace armada::float_service
