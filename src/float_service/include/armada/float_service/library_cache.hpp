#pragma once

// The expert libraries of every (task, policy version) the service serves,
// loaded on first use: from the configured list, else from
// <library_root>/<task>/<policy_version>/. A missing or invalid library is
// remembered, so it is reported once and costs nothing afterwards.

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "armada/config/float_config.hpp"
#include "armada/float_core/expert_library.hpp"

namespace armada::float_service {

struct LibraryLookup {
    std::shared_ptr<const float_core::ExpertLibrary> library;  // null when unusable
    std::string inherit_from;                                  // policy version whose calibration seeds this one
    std::string error;                                         // why it is unusable
    bool first_failure = false;                                // this lookup is the first to see `error`
};

class LibraryCache {
public:
    LibraryCache(std::vector<config::ExpertLibrarySettings> libraries, std::string library_root);

    // Thread-safe; the first call for a (task, version) loads it.
    LibraryLookup get(const std::string& task, const std::string& policy_version);
    std::size_t loaded() const;

private:
    struct Entry {
        std::shared_ptr<const float_core::ExpertLibrary> library;
        std::string inherit_from;
        std::string error;
    };

    std::vector<config::ExpertLibrarySettings> libraries_;
    std::string library_root_;
    mutable std::mutex mutex_;
    std::map<std::pair<std::string, std::string>, Entry> entries_;
};

}  // namespace armada::float_service
