#include "armada/zarr/replay_buffer.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <type_traits>

#include "armada/zarr/zarr_array.hpp"

namespace armada::zarr {

namespace {

namespace fs = std::filesystem;

// One array of data/ or meta/, with the row width it must have (0: one value per row).
Result<ZarrData> array(const std::string& root, const std::string& name, std::size_t width) {
    auto data = read_zarr_array(root + "/" + name);
    if (!data) {
        return data.error();
    }
    const bool scalar_rows = data->shape.size() == 1 || (data->shape.size() == 2 && data->shape[1] == 1);
    if (width == 0 ? !scalar_rows : data->row_size() != width) {
        return Error{
            fmt::format("{}/{}: rows of {} values, expected {}", root, name, data->row_size(), width == 0 ? 1 : width)};
    }
    return data;
}

// A data/ column: `width` values per row (0: one), one row per camera row.
template <class T>
Result<std::vector<T>> column(const std::string& root, const std::string& name, std::size_t width, std::size_t rows) {
    auto data = array(root, name, width);
    if (!data) return data.error();
    if (data->rows() != rows) {
        return Error{fmt::format("{}/{}: {} rows, the cameras have {}", root, name, data->rows(), rows)};
    }
    if constexpr (std::is_same_v<T, double>) {
        return to_doubles(*data, root + "/" + name);
    } else {
        return to_integers(*data, root + "/" + name);
    }
}

bool present(const std::string& root, const std::string& name) {
    std::error_code ec;
    return fs::exists(fs::path(root) / name / ".zarray", ec);
}

}  // namespace

Result<ReplayBuffer> read_replay_buffer(const std::string& path) {
    std::error_code ec;
    if (!fs::is_directory(path, ec)) {
        return Error{fmt::format("{}: not a zarr directory", path)};
    }
    ReplayBuffer buffer;
    auto side = read_zarr_array(path + "/data/side_cam");
    if (!side) return side.error();
    auto wrist = read_zarr_array(path + "/data/wrist_cam");
    if (!wrist) return wrist.error();
    if (side->dtype != "|u1" || side->shape.size() != 4 || side->shape[3] != 3) {
        return Error{fmt::format("{}/data/side_cam: expected N x H x W x 3 uint8 images", path)};
    }
    if (wrist->dtype != side->dtype || wrist->shape != side->shape) {
        return Error{fmt::format("{}/data/wrist_cam: its shape differs from data/side_cam's", path)};
    }
    buffer.rows = side->rows();
    buffer.height = static_cast<int>(side->shape[1]);
    buffer.width = static_cast<int>(side->shape[2]);
    buffer.side = std::move(side->bytes);
    buffer.wrist = std::move(wrist->bytes);

    struct Lowdim {
        const char* name;
        std::size_t width;
        std::vector<double>* out;
    };
    for (const Lowdim& l : {Lowdim{"data/tcp_pose", 9, &buffer.tcp_pose}, Lowdim{"data/gripper", 0, &buffer.gripper},
                            Lowdim{"data/action", 10, &buffer.action}}) {
        auto values = column<double>(path, l.name, l.width, buffer.rows);
        if (!values) return values.error();
        *l.out = std::move(values).value();
    }
    if (present(path, "data/action_mode")) {
        auto modes = column<std::int64_t>(path, "data/action_mode", 0, buffer.rows);
        if (!modes) return modes.error();
        buffer.action_mode = std::move(modes).value();
    }
    if (present(path, "data/sample_weight")) {
        auto weights = column<double>(path, "data/sample_weight", 0, buffer.rows);
        if (!weights) return weights.error();
        buffer.sample_weight.assign(weights->begin(), weights->end());
    }
    auto ends = array(path, "meta/episode_ends", 0);
    if (!ends) return ends.error();
    auto values = to_integers(*ends, path + "/meta/episode_ends");
    if (!values) return values.error();
    std::int64_t previous = 0;
    for (std::size_t k = 0; k < values->size(); ++k) {
        const std::int64_t end = (*values)[k];
        if (end < previous || end > static_cast<std::int64_t>(buffer.rows)) {
            return Error{
                fmt::format("{}/meta/episode_ends[{}] = {}: ends must not decrease, and stay within the {} rows", path,
                            k, end, buffer.rows)};
        }
        previous = end;
    }
    if (previous != static_cast<std::int64_t>(buffer.rows)) {
        return Error{fmt::format("{}/meta/episode_ends: the last episode ends at row {}, the data have {} rows", path,
                                 previous, buffer.rows)};
    }
    buffer.episode_ends = std::move(values).value();
    std::ifstream attributes(path + "/meta/.zattrs");
    if (attributes) {
        auto meta = nlohmann::json::parse(attributes, nullptr, false);
        if (meta.is_object() && meta.contains("episodes")) {
            buffer.episodes = meta["episodes"];
        }
    }
    return buffer;
}

Result<void> append_buffer(ReplayBuffer& into, ReplayBuffer&& more) {
    if (into.rows == 0 && into.episode_ends.empty()) {
        into = std::move(more);
        return success();
    }
    if (more.rows == 0) return success();
    if (more.height != into.height || more.width != into.width) {
        return Error{fmt::format("images of {}x{} cannot join images of {}x{}", more.width, more.height, into.width,
                                 into.height)};
    }
    const auto join = [&](auto& mine, auto& theirs, auto fill) {
        using Value = typename std::decay_t<decltype(mine)>::value_type;
        if (mine.empty() && theirs.empty()) return;
        if (mine.empty()) mine.assign(into.rows, static_cast<Value>(fill));
        if (theirs.empty()) theirs.assign(more.rows, static_cast<Value>(fill));
        mine.insert(mine.end(), theirs.begin(), theirs.end());
    };
    join(into.action_mode, more.action_mode, 1);  // ROBOT
    join(into.sample_weight, more.sample_weight, 1.0F);
    for (auto [mine, theirs] : {std::pair{&into.side, &more.side}, std::pair{&into.wrist, &more.wrist}}) {
        mine->insert(mine->end(), theirs->begin(), theirs->end());
    }
    for (auto [mine, theirs] : {std::pair{&into.tcp_pose, &more.tcp_pose}, std::pair{&into.gripper, &more.gripper},
                                std::pair{&into.action, &more.action}}) {
        mine->insert(mine->end(), theirs->begin(), theirs->end());
    }
    for (const std::int64_t end : more.episode_ends)
        into.episode_ends.push_back(end + static_cast<std::int64_t>(into.rows));
    if (into.episodes.is_array() && more.episodes.is_array()) {
        into.episodes.insert(into.episodes.end(), more.episodes.begin(), more.episodes.end());
    } else {
        into.episodes = nullptr;  // tags of only some episodes would misname the rest
    }
    into.rows += more.rows;
    more = ReplayBuffer{};
    return success();
}

Result<ReplayBufferWriter> ReplayBufferWriter::create(const std::string& root, const nlohmann::json& root_attributes,
                                                      const WriterOptions& options) {
    ReplayBufferWriter w;
    w.root_ = root;
    w.options_ = options;
    for (auto [dir, attrs] : {std::pair{root, root_attributes}, std::pair{root + "/data", nlohmann::json()}}) {
        if (auto g = create_group(dir, attrs.is_null() ? "" : attrs.dump(2) + "\n"); !g) return g.error();
    }
    const auto lowdim = [&](std::optional<ZarrArray>& into, const std::string& name, const char* dtype,
                            std::size_t width) -> Result<void> {
        auto a = ZarrArray::create(root + "/data/" + name, dtype,
                                   width ? std::vector<std::size_t>{width} : std::vector<std::size_t>{},
                                   options.lowdim_chunk_rows, options.compression);
        if (!a) return a.error();
        into.emplace(std::move(a).value());
        return success();
    };
    for (auto made : {lowdim(w.tcp_, "tcp_pose", "<f8", 9), lowdim(w.gripper_, "gripper", "<f8", 1),
                      lowdim(w.action_, "action", "<f8", 10), lowdim(w.mode_, "action_mode", "<i8", 0),
                      lowdim(w.timestamp_, "timestamp", "<f8", 0), lowdim(w.step_, "step", "<i8", 0)}) {
        if (!made) return made.error();
    }
    return w;
}

Result<void> ReplayBufferWriter::append(const ReplayRow& row, int height, int width) {
    if (!side_) {
        const std::vector<std::size_t> image{static_cast<std::size_t>(height), static_cast<std::size_t>(width), 3};
        auto s =
            ZarrArray::create(root_ + "/data/side_cam", "|u1", image, options_.image_chunk_rows, options_.compression);
        if (!s) return s.error();
        auto w =
            ZarrArray::create(root_ + "/data/wrist_cam", "|u1", image, options_.image_chunk_rows, options_.compression);
        if (!w) return w.error();
        side_.emplace(std::move(s).value());
        wrist_.emplace(std::move(w).value());
        height_ = height;
        width_ = width;
    } else if (height != height_ || width != width_) {
        return Error{fmt::format("{}: a {}x{} image among {}x{} ones", root_, width, height, width_, height_)};
    }
    for (auto result :
         {side_->append(row.side, 1), wrist_->append(row.wrist, 1), tcp_->append(row.tcp_pose.data(), 1),
          gripper_->append(&row.gripper, 1), action_->append(row.action.data(), 1), mode_->append(&row.action_mode, 1),
          timestamp_->append(&row.timestamp, 1), step_->append(&row.step, 1)}) {
        if (!result) return result.error();
    }
    ++rows_;
    return success();
}

void ReplayBufferWriter::end_episode(nlohmann::json tags) {
    ends_.push_back(static_cast<std::int64_t>(rows_));
    tags_.push_back(std::move(tags));
}

Result<void> ReplayBufferWriter::finish(const std::vector<float>* sample_weights) {
    if (auto g = create_group(root_ + "/meta", nlohmann::json{{"episodes", tags_}}.dump(2) + "\n"); !g) return g;
    if (sample_weights != nullptr) {
        auto w = ZarrArray::create(root_ + "/data/sample_weight", "<f4", {}, options_.lowdim_chunk_rows,
                                   options_.compression);
        if (!w) return w.error();
        if (auto r = w->append(sample_weights->data(), sample_weights->size()); !r) return r;
        if (auto r = w->close(); !r) return r;
    }
    auto episode_ends = ZarrArray::create(root_ + "/meta/episode_ends", "<i8", {},
                                          std::max<std::size_t>(ends_.size(), 1), options_.compression);
    if (!episode_ends) return episode_ends.error();
    if (auto r = episode_ends->append(ends_.data(), ends_.size()); !r) return r;
    for (auto* a : {&episode_ends.value(), &*tcp_, &*gripper_, &*action_, &*mode_, &*timestamp_, &*step_}) {
        if (auto r = a->close(); !r) return r;
    }
    if (side_) {
        for (auto* a : {&*side_, &*wrist_}) {
            if (auto r = a->close(); !r) return r;
        }
    }
    return success();
}

}  // namespace armada::zarr
