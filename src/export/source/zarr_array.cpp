#include "armada/export/zarr_array.hpp"

#include <blosc.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <numeric>

namespace armada::exporter {

namespace fs = std::filesystem;

namespace {

constexpr int blosc_level = 5;

Result<void> write_file(const fs::path& path, const void* data, std::size_t size) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
    if (!out.flush()) {
        return Error{fmt::format("{}: cannot write", path.string())};
    }
    return success();
}

Result<void> write_text(const fs::path& path, const std::string& text) { return write_file(path, text.data(), text.size()); }

}  // namespace

Result<void> create_zarr_group(const std::string& directory, const std::string& attributes_json) {
    std::error_code ec;
    fs::create_directories(directory, ec);
    if (ec) {
        return Error{fmt::format("{}: cannot create: {}", directory, ec.message())};
    }
    if (auto g = write_text(fs::path(directory) / ".zgroup", "{\"zarr_format\": 2}\n"); !g) {
        return g;
    }
    if (!attributes_json.empty()) {
        return write_text(fs::path(directory) / ".zattrs", attributes_json);
    }
    return success();
}

Result<ZarrArray> ZarrArray::create(const std::string& directory, const std::string& dtype,
                                    std::vector<std::size_t> row_shape, std::size_t chunk_rows,
                                    Compression compression) {
    ZarrArray a;
    a.directory_ = directory;
    a.dtype_ = dtype;
    a.row_shape_ = std::move(row_shape);
    a.item_size_ = static_cast<std::size_t>(std::stoi(dtype.substr(2)));
    a.row_bytes_ = std::accumulate(a.row_shape_.begin(), a.row_shape_.end(), a.item_size_, std::multiplies<>());
    a.chunk_rows_ = std::max<std::size_t>(chunk_rows, 1);
    a.compression_ = compression;
    std::error_code ec;
    fs::create_directories(directory, ec);
    if (ec) {
        return Error{fmt::format("{}: cannot create: {}", directory, ec.message())};
    }
    a.chunk_.reserve(a.row_bytes_ * a.chunk_rows_);
    return a;
}

Result<void> ZarrArray::append(const void* rows, std::size_t count) {
    const auto* bytes = static_cast<const std::uint8_t*>(rows);
    for (std::size_t r = 0; r < count; ++r) {
        chunk_.insert(chunk_.end(), bytes + r * row_bytes_, bytes + (r + 1) * row_bytes_);
        ++rows_;
        if (chunk_.size() == row_bytes_ * chunk_rows_) {
            if (auto written = write_chunk(); !written) {
                return written;
            }
        }
    }
    return success();
}

Result<void> ZarrArray::write_chunk() {
    chunk_.resize(row_bytes_ * chunk_rows_, 0);  // the edge chunk, padded with the fill value
    std::string key = std::to_string(chunks_written_++);
    for (std::size_t d = 0; d < row_shape_.size(); ++d) key += ".0";
    Result<void> written = success();
    if (compression_ == Compression::none) {
        written = write_file(fs::path(directory_) / key, chunk_.data(), chunk_.size());
    } else {
        std::vector<std::uint8_t> packed(chunk_.size() + BLOSC_MAX_OVERHEAD);
        const int size = blosc_compress_ctx(blosc_level, BLOSC_BITSHUFFLE, item_size_, chunk_.size(), chunk_.data(),
                                            packed.data(), packed.size(), "zstd", 0, 1);
        if (size <= 0) {
            return Error{fmt::format("{}/{}: blosc could not compress the chunk", directory_, key)};
        }
        written = write_file(fs::path(directory_) / key, packed.data(), static_cast<std::size_t>(size));
    }
    chunk_.clear();
    return written;
}

Result<void> ZarrArray::close() {
    if (!chunk_.empty()) {
        if (auto written = write_chunk(); !written) {
            return written;
        }
    }
    nlohmann::json shape = nlohmann::json::array({rows_});
    nlohmann::json chunks = nlohmann::json::array({chunk_rows_});
    for (auto d : row_shape_) {
        shape.push_back(d);
        chunks.push_back(d);
    }
    nlohmann::json compressor = nullptr;
    if (compression_ == Compression::blosc_zstd) {
        compressor = {{"id", "blosc"}, {"cname", "zstd"}, {"clevel", blosc_level}, {"shuffle", 2}, {"blocksize", 0}};
    }
    const nlohmann::json zarray{{"zarr_format", 2}, {"shape", shape},      {"chunks", chunks},
                                {"dtype", dtype_},  {"compressor", compressor}, {"fill_value", 0},
                                {"order", "C"},     {"filters", nullptr}};
    return write_text(fs::path(directory_) / ".zarray", zarray.dump(2) + "\n");
}

}  // namespace armada::exporter
