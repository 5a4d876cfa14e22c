#include "armada/exporter/writers.hpp"

#include "armada/zarr/replay_buffer.hpp"

#include <fmt/format.h>
#include <hdf5.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <functional>
#include <optional>

namespace armada::exporter {

namespace fs = std::filesystem;

const char* action_mode_name(ActionMode mode) {
    switch (mode) {
        case ActionMode::human: return "human";
        case ActionMode::robot: return "robot";
        case ActionMode::pre_intervention: return "pre_intervention";
        case ActionMode::intervention: return "intervention";
    }
    return "robot";
}

std::vector<float> sirius_weights(const std::vector<DatasetEpisode>& episodes) {
    std::size_t robot = 0, intervention = 0, counted = 0;
    for (const auto& e : episodes) {
        for (const auto& r : e.rows) {
            robot += r.mode == ActionMode::robot ? 1 : 0;
            intervention += r.mode == ActionMode::intervention ? 1 : 0;
            counted += r.mode != ActionMode::pre_intervention ? 1 : 0;
        }
    }
    const double intervention_weight =
        intervention > 0 && robot > 0 ? static_cast<double>(robot) / static_cast<double>(intervention) : 1.0;
    double total = 0.0;
    std::vector<float> weights;
    for (const auto& e : episodes) {
        for (const auto& r : e.rows) {
            const double w = r.mode == ActionMode::pre_intervention ? 0.0
                             : r.mode == ActionMode::intervention   ? intervention_weight
                                                                    : 1.0;
            weights.push_back(static_cast<float>(w));
            total += w;
        }
    }
    const double scale = total > 0 ? static_cast<double>(counted) / total : 1.0;
    for (auto& w : weights) w = static_cast<float>(static_cast<double>(w) * scale);
    return weights;
}

namespace {

// Both cameras of a row as RGB images of the export's one size.
struct Frames {
    cv::Mat side, wrist;
};

class FrameDecoder {
public:
    Result<Frames> decode(const DatasetEpisode& e, const DatasetRow& row) {
        Frames f;
        for (auto [jpeg, out, camera] :
             {std::tuple{&row.side_jpeg, &f.side, "side"}, std::tuple{&row.wrist_jpeg, &f.wrist, "wrist"}}) {
            cv::Mat bgr = cv::imdecode(*jpeg, cv::IMREAD_COLOR);
            if (bgr.empty()) {
                return Error{fmt::format("{} episode {} step {}: the {} camera's frame does not decode", e.robot_id,
                                         e.episode, row.step, camera)};
            }
            if (!size_) size_ = bgr.size();
            if (bgr.size() != *size_) {
                return Error{fmt::format("{} episode {} step {}: the {} camera's frame is {}x{}, the export's {}x{}",
                                         e.robot_id, e.episode, row.step, camera, bgr.cols, bgr.rows, size_->width,
                                         size_->height)};
            }
            cv::cvtColor(bgr, *out, cv::COLOR_BGR2RGB);
        }
        return f;
    }
    int height() const { return size_ ? size_->height : 0; }
    int width() const { return size_ ? size_->width : 0; }

private:
    std::optional<cv::Size> size_;
};

// The temporary path beside the target, renamed into place by commit().
class Staging {
public:
    static Result<Staging> begin(const std::string& target, bool overwrite) {
        std::error_code ec;
        if (fs::exists(target, ec) && !overwrite) {
            return Error{fmt::format("{}: exists (pass --overwrite to replace it)", target)};
        }
        Staging s;
        s.target_ = target;
        s.temporary_ = target + ".partial";
        fs::remove_all(s.temporary_, ec);
        if (const auto parent = fs::path(target).parent_path(); !parent.empty()) {
            fs::create_directories(parent, ec);
        }
        return s;
    }
    Staging(Staging&& other) noexcept : target_(std::move(other.target_)), temporary_(std::move(other.temporary_)) {
        other.temporary_.clear();
    }
    Staging(const Staging&) = delete;
    ~Staging() {
        if (!temporary_.empty()) {
            std::error_code ec;
            fs::remove_all(temporary_, ec);
        }
    }
    const std::string& path() const { return temporary_; }
    Result<void> commit() {
        std::error_code ec;
        fs::remove_all(target_, ec);
        fs::rename(temporary_, target_, ec);
        if (ec) {
            return Error{fmt::format("{}: cannot move the export into place: {}", target_, ec.message())};
        }
        temporary_.clear();
        return success();
    }

private:
    Staging() = default;
    std::string target_, temporary_;
};

nlohmann::json episode_tags(const DatasetEpisode& e, std::size_t rows) {
    return {{"robot_id", e.robot_id},
            {"task", e.task},
            {"policy_version", e.policy_version},
            {"episode", e.episode},
            {"operators", e.operators},
            {"detector", e.detector},
            {"detector_threshold", e.detector_threshold},
            {"verdict", e.verdict},
            {"rewound_steps", e.rewound_steps},
            {"rows", rows},
            {"source", e.source}};
}

void count_modes(ExportSummary& s, const DatasetEpisode& e) {
    for (const auto& r : e.rows) ++s.rows_per_mode[action_mode_name(r.mode)];
    s.rows += e.rows.size();
    ++s.episodes;
}

}  // namespace

Result<ExportSummary> write_replay_buffer(const std::string& path, const std::vector<DatasetEpisode>& episodes,
                                          const ExportOptions& options) {
    auto staging = Staging::begin(path, options.overwrite);
    if (!staging) return staging.error();
    auto writer = zarr::ReplayBufferWriter::create(
        staging->path(), {{"producer", "armada export"}, {"layout", "diffusion_policy.ReplayBuffer"}},
        {options.compression, options.image_chunk_rows, options.lowdim_chunk_rows});
    if (!writer) return writer.error();
    FrameDecoder decoder;
    ExportSummary summary;
    for (const auto& e : episodes) {
        for (const auto& r : e.rows) {
            auto frames = decoder.decode(e, r);
            if (!frames) return frames.error();
            zarr::ReplayRow row;
            row.side = frames->side.data;
            row.wrist = frames->wrist.data;
            row.tcp_pose = r.tcp_pose;
            row.gripper = r.gripper;
            row.action = r.action;
            row.action_mode = static_cast<std::int64_t>(r.mode);
            row.timestamp = static_cast<double>(r.stamp_ns) / 1e9;
            row.step = r.step;
            if (auto appended = writer->append(row, decoder.height(), decoder.width()); !appended) {
                return appended.error();
            }
        }
        count_modes(summary, e);
        writer->end_episode(episode_tags(e, e.rows.size()));
        if (options.progress) options.progress(summary.episodes, episodes.size());
    }
    const auto weights = options.sample_weights ? sirius_weights(episodes) : std::vector<float>{};
    if (auto finished = writer->finish(options.sample_weights ? &weights : nullptr); !finished) {
        return finished.error();
    }
    summary.image_height = decoder.height();
    summary.image_width = decoder.width();
    if (auto committed = staging->commit(); !committed) return committed.error();
    return summary;
}

// ---------------------------------------------------------------- robomimic HDF5

namespace {

// Closes an HDF5 handle with the function that fits it.
class Handle {
public:
    Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
    Handle(const Handle&) = delete;
    ~Handle() {
        if (id_ >= 0) close_(id_);
    }
    hid_t get() const { return id_; }
    bool ok() const { return id_ >= 0; }

private:
    hid_t id_;
    herr_t (*close_)(hid_t);
};

struct H5Writer {
    std::string file;
    bool compress = true;

    Error fail(const std::string& what) const { return Error{fmt::format("{}: HDF5 could not write {}", file, what)}; }

    Result<void> dataset(hid_t group, const std::string& name, hid_t type, std::vector<hsize_t> dims, const void* data,
                         const std::string& where) const {
        Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
        Handle properties(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
        if (!space.ok() || !properties.ok()) return fail(where + "/" + name);
        if (compress && dims[0] > 0) {
            std::vector<hsize_t> chunk = dims;
            chunk[0] = dims.size() > 2 ? 1 : std::min<hsize_t>(dims[0], 1024);  // an image per chunk
            H5Pset_chunk(properties.get(), static_cast<int>(chunk.size()), chunk.data());
            H5Pset_deflate(properties.get(), 4);
        }
        Handle set(H5Dcreate2(group, name.c_str(), type, space.get(), H5P_DEFAULT, properties.get(), H5P_DEFAULT),
                   H5Dclose);
        if (!set.ok() || (dims[0] > 0 && H5Dwrite(set.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)) {
            return fail(where + "/" + name);
        }
        return success();
    }

    // Variable-length UTF-8, which h5py reads as str.
    Result<void> attribute(hid_t object, const std::string& name, const std::string& value) const {
        Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
        H5Tset_size(type.get(), H5T_VARIABLE);
        H5Tset_cset(type.get(), H5T_CSET_UTF8);
        Handle space(H5Screate(H5S_SCALAR), H5Sclose);
        Handle a(H5Acreate2(object, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
        const char* text = value.c_str();
        if (!a.ok() || H5Awrite(a.get(), type.get(), &text) < 0) return fail("attribute " + name);
        return success();
    }

    Result<void> attribute(hid_t object, const std::string& name, double value) const {
        Handle space(H5Screate(H5S_SCALAR), H5Sclose);
        Handle a(H5Acreate2(object, name.c_str(), H5T_NATIVE_DOUBLE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
        if (!a.ok() || H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &value) < 0) return fail("attribute " + name);
        return success();
    }

    Result<void> attribute(hid_t object, const std::string& name, std::int64_t value) const {
        Handle space(H5Screate(H5S_SCALAR), H5Sclose);
        Handle a(H5Acreate2(object, name.c_str(), H5T_NATIVE_INT64, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
        if (!a.ok() || H5Awrite(a.get(), H5T_NATIVE_INT64, &value) < 0) return fail("attribute " + name);
        return success();
    }
};

std::int64_t sirius_mode(ActionMode m) {
    switch (m) {
        case ActionMode::human: return -1;
        case ActionMode::intervention: return 1;
        default: return 0;
    }
}

}  // namespace

Result<ExportSummary> write_robomimic(const std::string& path, const std::vector<DatasetEpisode>& episodes,
                                      const ExportOptions& options) {
    auto staging = Staging::begin(path, options.overwrite);
    if (!staging) return staging.error();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors come back as Results, not printed by the library
    H5Writer h5{staging->path(), options.compression != Compression::none};
    ExportSummary summary;
    FrameDecoder decoder;
    const auto weights = options.sample_weights ? sirius_weights(episodes) : std::vector<float>{};
    std::size_t weight_at = 0;
    {
        Handle file(H5Fcreate(staging->path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
        if (!file.ok()) return Error{fmt::format("{}: cannot create the HDF5 file", staging->path())};
        Handle data(H5Gcreate2(file.get(), "data", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
        if (!data.ok()) return h5.fail("data");
        for (std::size_t n = 0; n < episodes.size(); ++n) {
            const auto& e = episodes[n];
            const std::string name = fmt::format("demo_{}", n);
            const hsize_t t = e.rows.size();
            std::vector<std::uint8_t> side, wrist;
            std::vector<double> tcp, gripper, actions, rewards(t, 0.0);
            std::vector<std::int64_t> dones(t, 0), modes, labels;
            for (const auto& r : e.rows) {
                auto frames = decoder.decode(e, r);
                if (!frames) return frames.error();
                side.insert(side.end(), frames->side.data, frames->side.data + frames->side.total() * 3);
                wrist.insert(wrist.end(), frames->wrist.data, frames->wrist.data + frames->wrist.total() * 3);
                tcp.insert(tcp.end(), r.tcp_pose.begin(), r.tcp_pose.end());
                gripper.push_back(r.gripper);
                actions.insert(actions.end(), r.action.begin(), r.action.end());
                modes.push_back(sirius_mode(r.mode));
                labels.push_back(r.mode == ActionMode::pre_intervention ? -10 : sirius_mode(r.mode));
            }
            if (t > 0) {
                dones.back() = 1;
                rewards.back() = e.verdict == "success" ? 1.0 : 0.0;
            }
            Handle demo(H5Gcreate2(data.get(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
            if (!demo.ok()) return h5.fail("data/" + name);
            Handle obs(H5Gcreate2(demo.get(), "obs", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
            if (!obs.ok()) return h5.fail("data/" + name + "/obs");
            const auto height = static_cast<hsize_t>(decoder.height()), width = static_cast<hsize_t>(decoder.width());
            const std::string where = "data/" + name;
            for (auto written :
                 {h5.dataset(obs.get(), "side_cam", H5T_NATIVE_UINT8, {t, height, width, 3}, side.data(),
                             where + "/obs"),
                  h5.dataset(obs.get(), "wrist_cam", H5T_NATIVE_UINT8, {t, height, width, 3}, wrist.data(),
                             where + "/obs"),
                  h5.dataset(obs.get(), "tcp_pose", H5T_NATIVE_DOUBLE, {t, 9}, tcp.data(), where + "/obs"),
                  h5.dataset(obs.get(), "gripper", H5T_NATIVE_DOUBLE, {t, 1}, gripper.data(), where + "/obs"),
                  h5.dataset(demo.get(), "actions", H5T_NATIVE_DOUBLE, {t, 10}, actions.data(), where),
                  h5.dataset(demo.get(), "rewards", H5T_NATIVE_DOUBLE, {t}, rewards.data(), where),
                  h5.dataset(demo.get(), "dones", H5T_NATIVE_INT64, {t}, dones.data(), where),
                  h5.dataset(demo.get(), "action_modes", H5T_NATIVE_INT64, {t}, modes.data(), where),
                  h5.dataset(demo.get(), "intv_labels", H5T_NATIVE_INT64, {t}, labels.data(), where)}) {
                if (!written) return written.error();
            }
            if (options.sample_weights) {
                if (auto w = h5.dataset(demo.get(), "sample_weight", H5T_NATIVE_FLOAT, {t}, weights.data() + weight_at,
                                        where);
                    !w) {
                    return w.error();
                }
                weight_at += t;
            }
            const auto tags = episode_tags(e, t);
            for (const auto& [key, value] : tags.items()) {
                auto written = value.is_number_integer() ? h5.attribute(demo.get(), key, value.get<std::int64_t>())
                               : value.is_number()       ? h5.attribute(demo.get(), key, value.get<double>())
                               : value.is_string()       ? h5.attribute(demo.get(), key, value.get<std::string>())
                                                         : h5.attribute(demo.get(), key, value.dump());
                if (!written) return written.error();
            }
            if (auto a = h5.attribute(demo.get(), "num_samples", static_cast<std::int64_t>(t)); !a) return a.error();
            count_modes(summary, e);
            if (options.progress) options.progress(summary.episodes, episodes.size());
        }
        if (auto a = h5.attribute(data.get(), "total", static_cast<std::int64_t>(summary.rows)); !a) return a.error();
        const nlohmann::json env_args{{"env_name", episodes.empty() ? "" : episodes.front().task},
                                      {"env_kwargs", nlohmann::json::object()},
                                      {"producer", "armada export"}};
        if (auto a = h5.attribute(data.get(), "env_args", env_args.dump()); !a) return a.error();
        if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) return h5.fail("the file");
    }
    summary.image_height = decoder.height();
    summary.image_width = decoder.width();
    if (auto committed = staging->commit(); !committed) return committed.error();
    return summary;
}

}  // namespace armada::exporter
