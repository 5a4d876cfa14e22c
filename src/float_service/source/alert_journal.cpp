#include "armada/float_service/alert_journal.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "armada/common/durable_file.hpp"

namespace armada::float_service {

namespace {

constexpr std::string_view header =
    "# armada-float-alerts 1: robot, task, policy version, episode, its first embedding's stamp (ns), segment\n";
constexpr std::streamoff read_at_most = 1 << 20;

// A key is one line's fields; ids never hold tabs or newlines (refused at record).
std::string key_of(const msg::FailureAlert& a, std::int64_t episode_started_ns) {
    return fmt::format("{}\t{}\t{}\t{}\t{}\t{}", a.robot_id().to_string(), a.episode().task().to_string(),
                       a.episode().policy_version().to_string(), a.episode().episode(), episode_started_ns,
                       a.segment());
}

bool well_formed(const std::string& line) {
    std::vector<std::string> fields;
    std::stringstream in(line);
    for (std::string field; std::getline(in, field, '\t');) fields.push_back(field);
    const auto is_number = [](const std::string& s) {
        const std::size_t digits = s.starts_with('-') ? 1 : 0;
        return s.size() > digits && s.size() <= 20 && s.find_first_not_of("0123456789", digits) == std::string::npos;
    };
    return fields.size() == 6 && !fields[0].empty() && is_number(fields[3]) && is_number(fields[4]) &&
           is_number(fields[5]);
}

std::string system_error(const std::string& what, const std::string& path, int error) {
    return fmt::format("{} {}: {}", what, path, std::strerror(error));
}

}  // namespace

Result<std::unique_ptr<AlertJournal>> AlertJournal::open(std::string path) {
    std::vector<std::string> lines;
    std::size_t skipped = 0;
    if (std::ifstream in(path, std::ios::binary | std::ios::ate); in) {
        const std::streamoff size = in.tellg();
        const bool truncated = size > read_at_most;
        in.seekg(truncated ? size - read_at_most : 0);
        std::string line;
        if (truncated) std::getline(in, line);  // the partial line the read started in
        while (std::getline(in, line)) {
            if (line.empty() || line.front() == '#') continue;
            if (in.eof() || !well_formed(line)) {
                ++skipped;  // no newline yet: torn mid-append
                continue;
            }
            lines.push_back(line);
        }
        if (in.bad()) {
            return Error{system_error("cannot read the alert journal", path, errno)};
        }
    } else if (errno != ENOENT) {
        return Error{system_error("cannot open the alert journal", path, errno)};
    }
    const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0640);
    if (fd < 0) {
        return Error{system_error("cannot open the alert journal for appending", path, errno)};
    }
    std::unique_ptr<AlertJournal> journal(new AlertJournal(std::move(path), fd));
    journal->skipped_lines_ = skipped;
    for (auto& line : lines) journal->remember(std::move(line));
    // Rewritten whole: a header for a new file, the torn line gone, the newest `kept` only.
    if (lines.empty() || skipped > 0 || lines.size() > kept) {
        if (auto compacted = journal->compact(); !compacted) {
            return compacted.error();
        }
    }
    return journal;
}

AlertJournal::AlertJournal(std::string path, int fd) : path_(std::move(path)), fd_(fd) {}

AlertJournal::~AlertJournal() {
    ::close(fd_);
}

void AlertJournal::remember(std::string key) {
    if (!keys_.insert(key).second) return;
    order_.push_back(std::move(key));
    while (order_.size() > kept) {
        keys_.erase(order_.front());
        order_.pop_front();
    }
}

bool AlertJournal::raised(const msg::FailureAlert& alert, std::int64_t episode_started_ns) const {
    std::lock_guard lock(mutex_);
    return keys_.contains(key_of(alert, episode_started_ns));
}

std::size_t AlertJournal::size() const {
    std::lock_guard lock(mutex_);
    return order_.size();
}

Result<void> AlertJournal::record(const msg::FailureAlert& alert, std::int64_t episode_started_ns) {
    std::string key = key_of(alert, episode_started_ns);
    if (key.find('\n') != std::string::npos || std::count(key.begin(), key.end(), '\t') != 5) {
        return Error{fmt::format("alert journal {}: an id with a tab or newline is not recorded", path_)};
    }
    std::lock_guard lock(mutex_);
    const std::string line = key + "\n";
    if (const int error = write_fully(fd_, line.data(), line.size()); error != 0) {
        return Error{system_error("cannot append to the alert journal", path_, error)};
    }
    if (auto synced = sync_file(fd_, path_); !synced) {
        return synced;
    }
    remember(std::move(key));
    if (++appended_since_compaction_ >= kept) {
        return compact();
    }
    return success();
}

// Called with mutex_ held, or before the journal is shared.
Result<void> AlertJournal::compact() {
    std::string bytes(header);
    for (const auto& key : order_) bytes += key + "\n";
    if (auto written = write_file_durably(path_, bytes); !written) {
        return written;
    }
    // The old descriptor names the replaced file: append to the new one.
    const int fd = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
    if (fd < 0) {
        return Error{system_error("cannot open the alert journal for appending", path_, errno)};
    }
    ::close(fd_);
    fd_ = fd;
    appended_since_compaction_ = 0;
    return success();
}

}  // namespace armada::float_service
