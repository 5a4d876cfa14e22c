#include "armada/float_service/alert_journal.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <optional>
#include <sstream>
#include <vector>

#include "armada/common/durable_file.hpp"

namespace armada::float_service {

namespace {

constexpr std::string_view header =
    "# armada-float-alerts 1: robot, task, policy version, episode, segment, the alerting embedding's stamp (ns)\n";
constexpr off_t read_at_most = 1 << 20;

// robot, task, policy version, episode, segment; ids never hold tabs or newlines (refused at record).
std::string key_of(const msg::FailureAlert& a) {
    return fmt::format("{}\t{}\t{}\t{}\t{}", a.robot_id().to_string(), a.episode().task().to_string(),
                       a.episode().policy_version().to_string(), a.episode().episode(), a.segment());
}

// A whole field that is a number of type T (no sign unless T has one, no overflow).
template <class T>
std::optional<T> number(const std::string& field) {
    T value{};
    const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), value);
    if (error != std::errc() || end != field.data() + field.size() || field.empty()) return std::nullopt;
    return value;
}

// The key and the stamp of a well-formed line.
std::optional<std::pair<std::string, std::int64_t>> parse(const std::string& line) {
    std::vector<std::string> fields;
    std::stringstream in(line);
    for (std::string field; std::getline(in, field, '\t');) fields.push_back(field);
    if (fields.size() != 6 || fields[0].empty() || !number<std::uint32_t>(fields[3]) ||
        !number<std::uint32_t>(fields[4])) {
        return std::nullopt;
    }
    const auto stamp = number<std::int64_t>(fields[5]);
    if (!stamp) return std::nullopt;
    return std::pair{line.substr(0, line.rfind('\t')), *stamp};
}

std::string system_error(const std::string& what, const std::string& path, int error) {
    return fmt::format("{} {}: {}", what, path, std::strerror(error));
}

// The file's last `read_at_most` bytes, from the first line that starts in them.
Result<std::string> read_tail(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        if (errno == ENOENT) return std::string();
        return Error{system_error("cannot open the alert journal", path, errno)};
    }
    struct stat st {};
    std::string bytes;
    int error = ::fstat(fd, &st) == 0 ? 0 : errno;
    if (error == 0) {
        // One byte before the window tells whether it starts at a line's start.
        const off_t start = std::max<off_t>(0, st.st_size - read_at_most - 1);
        bytes.resize(static_cast<std::size_t>(st.st_size - start));
        std::size_t got = 0;
        while (got < bytes.size()) {
            const ssize_t n = ::pread(fd, bytes.data() + got, bytes.size() - got, start + static_cast<off_t>(got));
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) {
                error = n < 0 ? errno : EIO;
                break;
            }
            got += static_cast<std::size_t>(n);
        }
        if (error == 0 && start > 0) {
            const auto first_line = bytes.find('\n');
            bytes.erase(0, first_line == std::string::npos ? bytes.size() : first_line + 1);
        }
    }
    ::close(fd);
    if (error != 0) {
        return Error{system_error("cannot read the alert journal", path, error)};
    }
    return bytes;
}

}  // namespace

Result<std::unique_ptr<AlertJournal>> AlertJournal::open(std::string path) {
    auto bytes = read_tail(path);
    if (!bytes) {
        return bytes.error();
    }
    std::unique_ptr<AlertJournal> journal(new AlertJournal(std::move(path)));
    std::size_t lines = 0;
    std::size_t from = 0;
    while (from < bytes->size()) {
        const auto end = bytes->find('\n', from);
        if (end == std::string::npos) {
            ++journal->skipped_lines_;  // no newline yet: torn mid-append
            break;
        }
        const std::string line = bytes->substr(from, end - from);
        from = end + 1;
        if (line.empty() || line.starts_with("# ")) continue;
        if (auto parsed = parse(line)) {
            journal->remember(parsed->first, parsed->second);
            ++lines;
        } else {
            ++journal->skipped_lines_;
        }
    }
    if (auto opened = journal->reopen(); !opened) {
        return opened.error();
    }
    // Rewritten whole: a header for a new file, the torn line gone, the newest `kept` only.
    if (lines == 0 || journal->skipped_lines_ > 0 || lines > kept) {
        if (auto compacted = journal->compact(); !compacted) {
            return compacted.error();
        }
    }
    return journal;
}

AlertJournal::AlertJournal(std::string path) : path_(std::move(path)) {}

AlertJournal::~AlertJournal() {
    if (fd_ >= 0) ::close(fd_);
}

void AlertJournal::remember(const std::string& key, std::int64_t alert_stamp_ns) {
    auto [stamp, created] = stamps_.try_emplace(key, alert_stamp_ns);
    stamp->second = std::max(stamp->second, alert_stamp_ns);
    if (!created) {
        order_.erase(number_of_.at(key));
    }
    number_of_[key] = next_number_;
    order_.emplace(next_number_++, key);
    while (order_.size() > kept) {
        const auto oldest = order_.begin();
        stamps_.erase(oldest->second);
        number_of_.erase(oldest->second);
        order_.erase(oldest);
    }
}

bool AlertJournal::raised(const msg::FailureAlert& alert, std::int64_t episode_first_seen_ns) const {
    std::lock_guard lock(mutex_);
    const auto found = stamps_.find(key_of(alert));
    return found != stamps_.end() && found->second >= episode_first_seen_ns;
}

std::size_t AlertJournal::size() const {
    std::lock_guard lock(mutex_);
    return stamps_.size();
}

std::string AlertJournal::compaction_error() const {
    std::lock_guard lock(mutex_);
    return compaction_error_;
}

Result<void> AlertJournal::record(const msg::FailureAlert& alert, std::int64_t alert_stamp_ns) {
    const std::string key = key_of(alert);
    if (key.find('\n') != std::string::npos || std::count(key.begin(), key.end(), '\t') != 4 || key.starts_with("# ")) {
        return Error{fmt::format(
            "alert journal {}: an id with a tab or newline, or starting with '# ', is not recorded", path_)};
    }
    std::lock_guard lock(mutex_);
    if (fd_ < 0) {
        if (auto opened = reopen(); !opened) {
            return opened;
        }
    }
    const std::string line = fmt::format("{}\t{}\n", key, alert_stamp_ns);
    struct stat before {};
    if (::fstat(fd_, &before) != 0) {
        return Error{system_error("cannot append to the alert journal", path_, errno)};
    }
    int error = write_fully(fd_, line.data(), line.size());
    Result<void> synced = error == 0 ? sync_file(fd_, path_) : success();
    if (error != 0 || !synced) {
        // Half a line would glue onto the next one: cut back to where it was.
        (void)::ftruncate(fd_, before.st_size);
        if (error != 0) {
            return Error{system_error("cannot append to the alert journal", path_, error)};
        }
        return synced;
    }
    remember(key, alert_stamp_ns);
    if (++appended_since_compaction_ >= kept) {
        appended_since_compaction_ = 0;  // a failed rewrite is tried again after as many appends
        if (auto compacted = compact(); !compacted) {
            compaction_error_ = compacted.error().message;
        } else {
            compaction_error_.clear();
        }
    }
    return success();
}

// Called with mutex_ held, or before the journal is shared.
Result<void> AlertJournal::compact() {
    std::string bytes(header);
    for (const auto& [number, key] : order_) bytes += fmt::format("{}\t{}\n", key, stamps_.at(key));
    auto written = write_file_durably(path_, bytes);
    // The rename may have happened even when the write reports a failure (the
    // folder's sync): append to whatever file the path names now.
    if (auto opened = reopen(); !opened) {
        return opened;
    }
    return written;
}

Result<void> AlertJournal::reopen() {
    struct stat named {};
    struct stat held {};
    if (fd_ >= 0 && ::stat(path_.c_str(), &named) == 0 && ::fstat(fd_, &held) == 0 && named.st_ino == held.st_ino &&
        named.st_dev == held.st_dev) {
        return success();
    }
    const int fd = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0640);
    const int error = errno;
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
    if (fd_ < 0) {
        return Error{system_error("cannot open the alert journal for appending", path_, error)};
    }
    return success();
}

}  // namespace armada::float_service
