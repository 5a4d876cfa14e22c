#include "armada/episode_store/episode_store.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>

#include "armada/common/durable_file.hpp"
#include "armada/common/input_file.hpp"

namespace armada::episode_store {

namespace fs = std::filesystem;

namespace {

constexpr const char* steps_file = "steps.jsonl";
constexpr const char* summary_file = "episode.json";
constexpr const char* episode_prefix = "episode_";

std::string camera_file(const std::string& camera) {
    return camera + ".jpg.bin";
}

Result<int> open_append(const std::string& path) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) {
        return Error{fmt::format("{}: cannot open for writing: {}", path, std::strerror(errno))};
    }
    return fd;
}

// One write() per record: a reader sees whole lines, or a torn last one.
Result<void> write_all(int fd, const void* data, std::size_t size, const std::string& what) {
    if (const int error = write_fully(fd, data, size); error != 0) {
        return Error{fmt::format("{}: write failed: {}", what, std::strerror(error))};
    }
    return success();
}

// After a failed write: each file cut back to its size before it (a full
// disk may have taken part of it), so what follows lands where it is named.
// The write's error, with the cutting's if that failed too.
Error cut_back(const Error& failed, std::initializer_list<std::pair<int, std::uint64_t>> files) {
    for (const auto& [fd, size] : files) {
        if (::ftruncate(fd, static_cast<off_t>(size)) != 0) {
            return Error{
                fmt::format("{}; and cutting the partial write off failed: {}", failed.message, std::strerror(errno))};
        }
    }
    return failed;
}

nlohmann::json step_to_json(const StepRecord& s) {
    nlohmann::json line{{"kind", s.step == 0 ? "start" : "step"},
                        {"step", s.step},
                        {"segment", s.segment},
                        {"source", control_source_name(s.source)},
                        {"stamp_ns", s.stamp_ns},
                        {"pose", s.pose},
                        {"gripper", s.gripper},
                        {"action", s.action},
                        {"embedding", s.embedding},
                        {"side", {s.side.offset, s.side.length}},
                        {"wrist", {s.wrist.offset, s.wrist.length}}};
    if (!s.scene_features.empty()) line["scene_features"] = s.scene_features;
    return line;
}

StepRecord step_from_json(const nlohmann::json& j) {
    StepRecord s;
    s.step = j.at("step").get<int>();
    s.segment = j.at("segment").get<std::uint32_t>();
    const auto source = parse_control_source(j.at("source").get<std::string>());
    if (!source) {
        throw std::invalid_argument("unknown source '" + j.at("source").get<std::string>() + "'");
    }
    s.source = *source;
    s.stamp_ns = j.at("stamp_ns").get<std::int64_t>();
    s.pose = j.at("pose").get<std::array<double, 9>>();
    s.gripper = j.at("gripper").get<double>();
    s.action = j.at("action").get<std::array<double, 4>>();
    s.embedding = j.at("embedding").get<std::vector<float>>();
    if (j.contains("scene_features")) s.scene_features = j.at("scene_features").get<std::vector<double>>();
    s.side = {j.at("side").at(0).get<std::uint64_t>(), j.at("side").at(1).get<std::uint32_t>()};
    s.wrist = {j.at("wrist").at(0).get<std::uint64_t>(), j.at("wrist").at(1).get<std::uint32_t>()};
    return s;
}

}  // namespace

const char* control_source_name(ControlSource source) {
    switch (source) {
        case ControlSource::human: return "HUMAN";
        case ControlSource::robot: return "ROBOT";
        case ControlSource::pre_intervention: return "PRE_INTV";
        case ControlSource::intervention: return "INTV";
    }
    return "ROBOT";
}

std::optional<ControlSource> parse_control_source(const std::string& name) {
    for (auto source :
         {ControlSource::human, ControlSource::robot, ControlSource::pre_intervention, ControlSource::intervention}) {
        if (name == control_source_name(source)) {
            return source;
        }
    }
    return std::nullopt;
}

Result<EpisodeWriter> EpisodeWriter::create(const std::string& root, const std::string& robot_id, std::uint32_t episode,
                                            const nlohmann::json& header) {
    EpisodeWriter writer;
    writer.directory_ = (fs::path(root) / robot_id / fmt::format("{}{:06}", episode_prefix, episode)).string();
    std::error_code error;
    fs::create_directories(writer.directory_, error);
    if (error) {
        return Error{fmt::format("{}: cannot create the episode folder: {}", writer.directory_, error.message())};
    }
    auto steps = open_append((fs::path(writer.directory_) / steps_file).string());
    auto side = open_append((fs::path(writer.directory_) / camera_file("side")).string());
    auto wrist = open_append((fs::path(writer.directory_) / camera_file("wrist")).string());
    if (!steps || !side || !wrist) {
        for (auto* fd : {&steps, &side, &wrist}) {
            if (*fd) {
                ::close(fd->value());
            }
        }
        return !steps ? steps.error() : (!side ? side.error() : wrist.error());
    }
    writer.steps_fd_ = steps.value();
    writer.side_fd_ = side.value();
    writer.wrist_fd_ = wrist.value();
    // A folder written before (a reused number) is appended to: offsets and
    // cut-backs count from what is there.
    for (const auto& [fd, size] : {std::pair{writer.steps_fd_, &writer.steps_size_},
                                   {writer.side_fd_, &writer.side_size_},
                                   {writer.wrist_fd_, &writer.wrist_size_}}) {
        struct stat st {};
        if (::fstat(fd, &st) == 0) {
            *size = static_cast<std::uint64_t>(st.st_size);
        }
    }
    nlohmann::json line = header;
    line["kind"] = "header";
    if (auto written = writer.append_line(line); !written) {
        return written.error();
    }
    // The new folder and its files are named on disk before the first step.
    for (const auto& folder : {writer.directory_, fs::path(writer.directory_).parent_path().string()}) {
        if (auto synced = sync_directory(folder); !synced) {
            return synced.error();
        }
    }
    if (auto synced = writer.sync(); !synced) {
        return synced.error();
    }
    return writer;
}

EpisodeWriter::EpisodeWriter(EpisodeWriter&& other) noexcept {
    *this = std::move(other);
}

EpisodeWriter& EpisodeWriter::operator=(EpisodeWriter&& other) noexcept {
    if (this != &other) {
        close_all();
        directory_ = std::move(other.directory_);
        steps_fd_ = std::exchange(other.steps_fd_, -1);
        side_fd_ = std::exchange(other.side_fd_, -1);
        wrist_fd_ = std::exchange(other.wrist_fd_, -1);
        steps_size_ = other.steps_size_;
        side_size_ = other.side_size_;
        wrist_size_ = other.wrist_size_;
        last_sync_ = other.last_sync_;
    }
    return *this;
}

EpisodeWriter::~EpisodeWriter() {
    close_all();
}

void EpisodeWriter::close_all() {
    for (int* fd : {&steps_fd_, &side_fd_, &wrist_fd_}) {
        if (*fd >= 0) {
            ::close(*fd);
            *fd = -1;
        }
    }
}

Result<void> EpisodeWriter::append_line(const nlohmann::json& line) {
    const std::string text = line.dump() + '\n';
    if (auto written = write_all(steps_fd_, text.data(), text.size(), (fs::path(directory_) / steps_file).string());
        !written) {
        return written;
    }
    steps_size_ += text.size();
    return success();
}

Result<void> EpisodeWriter::append_step(StepRecord step, const std::vector<std::uint8_t>& side_jpeg,
                                        const std::vector<std::uint8_t>& wrist_jpeg) {
    const auto append_image = [&](int fd, std::uint64_t& size, const std::vector<std::uint8_t>& jpeg,
                                  const char* camera, ImageRef& ref) -> Result<void> {
        ref = {size, static_cast<std::uint32_t>(jpeg.size())};
        if (auto written =
                write_all(fd, jpeg.data(), jpeg.size(), (fs::path(directory_) / camera_file(camera)).string());
            !written) {
            return written.error();
        }
        size += jpeg.size();
        return success();
    };
    const std::uint64_t side_before = side_size_;
    const std::uint64_t wrist_before = wrist_size_;
    const std::uint64_t steps_before = steps_size_;
    auto appended = append_image(side_fd_, side_size_, side_jpeg, "side", step.side);
    if (appended) {
        appended = append_image(wrist_fd_, wrist_size_, wrist_jpeg, "wrist", step.wrist);
    }
    if (appended) {
        appended = append_line(step_to_json(step));
    }
    if (!appended) {
        // The episode ends at the last whole step.
        side_size_ = side_before;
        wrist_size_ = wrist_before;
        steps_size_ = steps_before;
        return cut_back(appended.error(),
                        {{side_fd_, side_before}, {wrist_fd_, wrist_before}, {steps_fd_, steps_before}});
    }
    return sync_if_due();
}

Result<void> EpisodeWriter::append_whole_line(const nlohmann::json& line) {
    const std::uint64_t before = steps_size_;
    if (auto written = append_line(line); !written) {
        steps_size_ = before;
        return cut_back(written.error(), {{steps_fd_, before}});
    }
    return success();
}

Result<void> EpisodeWriter::append_event(const nlohmann::json& event) {
    if (auto written = append_whole_line(event); !written) {
        return written;
    }
    // Events (verdicts, rewinds, takeovers) are few and decide what the episode means.
    return sync();
}

Result<void> EpisodeWriter::append_step_line(const nlohmann::json& line) {
    if (auto written = append_whole_line(line); !written) {
        return written;
    }
    return sync_if_due();
}

// At most a second of steps is lost to a power cut; a killed process loses none.
Result<void> EpisodeWriter::sync_if_due() {
    if (std::chrono::steady_clock::now() - last_sync_ >= std::chrono::seconds(1)) {
        return sync();
    }
    return success();
}

Result<void> EpisodeWriter::sync() {
    for (const auto& [fd, name] : {std::pair{steps_fd_, std::string(steps_file)},
                                   {side_fd_, camera_file("side")},
                                   {wrist_fd_, camera_file("wrist")}}) {
        if (auto synced = sync_file(fd, (fs::path(directory_) / name).string()); !synced) {
            return synced;
        }
    }
    last_sync_ = std::chrono::steady_clock::now();
    return success();
}

Result<void> EpisodeWriter::finish(const nlohmann::json& summary) {
    if (auto synced = sync(); !synced) {
        return synced;
    }
    return write_episode_summary(directory_, summary);
}

Result<void> write_episode_summary(const std::string& directory, const nlohmann::json& summary) {
    const fs::path path = fs::path(directory) / summary_file;
    if (auto written = write_file_durably(path.string(), summary.dump(2) + '\n'); !written) {
        return Error{fmt::format("cannot write the episode summary: {}", written.error().message)};
    }
    return success();
}

namespace {

// A step's embedding written after it (a policy process's): onto that step, kept or rewound.
void apply_embedding(EpisodeLog& log, const nlohmann::json& line) {
    const int step = line.at("step").get<int>();
    const auto segment = line.at("segment").get<std::uint32_t>();
    auto embedding = line.at("embedding").get<std::vector<float>>();
    for (auto* steps : {&log.steps, &log.rewound}) {
        // From the back: an embedding comes a step or two after its step.
        for (auto s = steps->rbegin(); s != steps->rend(); ++s) {
            if (s->step == step && s->segment == segment) {
                s->embedding = std::move(embedding);
                return;
            }
        }
    }
}

}  // namespace

Result<EpisodeLog> read_episode(const std::string& directory) {
    EpisodeLog log;
    log.directory = directory;
    const std::string path = (fs::path(directory) / steps_file).string();
    constexpr std::uintmax_t max_steps_bytes = std::uintmax_t{4} << 30;
    if (auto size = input_file_size(path, max_steps_bytes); !size) {
        return Error{fmt::format("{}: {}", path, size.error().message)};
    }
    std::ifstream in(path);
    if (!in) {
        return Error{fmt::format("{}: cannot read the episode (missing or not readable)", path)};
    }
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) {
        lines.push_back(line);
    }
    // A line without its newline was being written when the node died.
    in.clear();
    in.seekg(-1, std::ios::end);
    const bool ends_with_newline = in && in.get() == '\n';
    for (std::size_t n = 0; n < lines.size(); ++n) {
        const bool last = n + 1 == lines.size();
        auto line = nlohmann::json::parse(lines[n], nullptr, false);
        if (line.is_discarded() || !line.is_object() || !line.contains("kind")) {
            if (last && !ends_with_newline) {
                log.torn_tail = true;
                break;
            }
            return Error{fmt::format("{}:{}: not an episode record (invalid JSON)", path, n + 1)};
        }
        try {
            const std::string kind = line.at("kind").get<std::string>();
            if (n == 0) {
                if (kind != "header") {
                    return Error{fmt::format("{}:1: the first line must be the header, got '{}'", path, kind)};
                }
                log.header = std::move(line);
            } else if (kind == "step") {
                log.steps.push_back(step_from_json(line));
            } else if (kind == "start") {
                log.start = step_from_json(line);
            } else if (kind == "embedding") {
                apply_embedding(log, line);
            } else {
                if (kind == "rewind") {
                    const int to = line.at("to").get<int>();
                    auto first_gone = std::find_if(log.steps.begin(), log.steps.end(),
                                                   [&](const StepRecord& s) { return s.step > to; });
                    log.rewound.insert(log.rewound.end(), first_gone, log.steps.end());
                    log.steps.erase(first_gone, log.steps.end());
                }
                log.events.push_back(std::move(line));
            }
        } catch (const std::exception& error) {
            return Error{fmt::format("{}:{}: malformed record: {}", path, n + 1, error.what())};
        }
    }
    if (lines.empty()) {
        return Error{fmt::format("{}: empty (no header)", path)};
    }
    const fs::path summary_path = fs::path(directory) / summary_file;
    if (fs::exists(summary_path)) {
        std::ifstream summary(summary_path);
        auto parsed = nlohmann::json::parse(summary, nullptr, false);
        if (parsed.is_discarded()) {
            return Error{fmt::format("{}: invalid JSON", summary_path.string())};
        }
        log.summary = std::move(parsed);
    }
    return log;
}

Result<std::vector<std::uint8_t>> read_image(const std::string& directory, const std::string& camera,
                                             const ImageRef& ref) {
    const std::string path = (fs::path(directory) / camera_file(camera)).string();
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return Error{fmt::format("{}: cannot read", path)};
    }
    // Checked before allocating what the line claims.
    std::error_code error;
    const auto size = fs::file_size(path, error);
    if (error || ref.offset > size || ref.length > size - ref.offset) {
        return Error{
            fmt::format("{}: frame at offset {} ({} bytes) is past the end of the file", path, ref.offset, ref.length)};
    }
    std::vector<std::uint8_t> bytes(ref.length);
    in.seekg(static_cast<std::streamoff>(ref.offset));
    in.read(reinterpret_cast<char*>(bytes.data()), ref.length);
    if (!in) {
        return Error{
            fmt::format("{}: frame at offset {} ({} bytes) is past the end of the file", path, ref.offset, ref.length)};
    }
    return bytes;
}

std::vector<std::string> list_episodes(const std::string& root, const std::string& robot_id) {
    std::vector<std::string> folders;
    std::error_code error;
    for (const auto& entry : fs::directory_iterator(fs::path(root) / robot_id, error)) {
        if (entry.is_directory() && entry.path().filename().string().starts_with(episode_prefix)) {
            folders.push_back(entry.path().string());
        }
    }
    std::sort(folders.begin(), folders.end());
    return folders;
}

Result<std::vector<std::string>> list_store_episodes(const std::string& root) {
    std::error_code error;
    if (!fs::is_directory(root, error)) {
        return Error{fmt::format("{}: not an episode store folder", root)};
    }
    std::vector<std::string> robots;
    for (const auto& entry : fs::directory_iterator(root, error)) {
        if (entry.is_directory()) robots.push_back(entry.path().filename().string());
    }
    std::sort(robots.begin(), robots.end());
    std::vector<std::string> folders;
    for (const auto& robot_id : robots) {
        const auto episodes = list_episodes(root, robot_id);
        folders.insert(folders.end(), episodes.begin(), episodes.end());
    }
    return folders;
}

std::uint32_t next_episode_number(const std::string& root, const std::string& robot_id) {
    std::uint32_t next = 0;
    for (const auto& folder : list_episodes(root, robot_id)) {
        const std::string name = fs::path(folder).filename().string().substr(std::strlen(episode_prefix));
        char* end = nullptr;
        const unsigned long number = std::strtoul(name.c_str(), &end, 10);
        if (end != name.c_str() && *end == '\0') {
            next = std::max(next, static_cast<std::uint32_t>(number + 1));
        }
    }
    return next;
}

Result<std::uint32_t> read_episode_counter(const std::string& path) {
    std::error_code error;
    if (!fs::exists(path, error)) {
        return std::uint32_t{0};
    }
    if (auto size = input_file_size(path, 64); !size) {
        return Error{fmt::format("{}: {}", path, size.error().message)};
    }
    std::ifstream in(path);
    char bytes[64];
    in.read(bytes, sizeof(bytes));
    std::string text(bytes, static_cast<std::size_t>(in.gcount()));
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) {
        text.pop_back();
    }
    std::uint32_t next = 0;
    const auto [end, parsed] = std::from_chars(text.data(), text.data() + text.size(), next);
    if (text.empty() || parsed != std::errc() || end != text.data() + text.size()) {
        return Error{fmt::format("{}: '{}' is not an episode number", path, text)};
    }
    return next;
}

Result<void> write_episode_counter(const std::string& path, std::uint32_t next) {
    return write_file_durably(path, fmt::format("{}\n", next));
}

}  // namespace armada::episode_store
