#include "armada/zarr/zarr_array.hpp"

#include <blosc.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numeric>

#include "armada/common/input_file.hpp"

namespace armada::zarr {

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

Result<void> write_text(const fs::path& path, const std::string& text) {
    return write_file(path, text.data(), text.size());
}

}  // namespace

Result<void> create_group(const std::string& directory, const std::string& attributes_json) {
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
    const nlohmann::json zarray{{"zarr_format", 2}, {"shape", shape},           {"chunks", chunks},
                                {"dtype", dtype_},  {"compressor", compressor}, {"fill_value", 0},
                                {"order", "C"},     {"filters", nullptr}};
    return write_text(fs::path(directory_) / ".zarray", zarray.dump(2) + "\n");
}

}  // namespace armada::zarr

namespace armada::zarr {

namespace {

// Bounded before reading: a chunk file cannot hold more than its chunk (and blosc's header).
Result<std::vector<std::uint8_t>> read_bytes(const fs::path& path, std::uintmax_t max_bytes) {
    if (auto size = input_file_size(path.string(), max_bytes); !size) {
        return Error{fmt::format("{}: {}", path.string(), size.error().message)};
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return Error{fmt::format("{}: cannot open", path.string())};
    }
    return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

template <class T>
void widen(const ZarrData& data, auto& out) {
    const std::size_t count = data.bytes.size() / sizeof(T);
    out.resize(count);
    for (std::size_t k = 0; k < count; ++k) {
        T value;
        std::memcpy(&value, data.bytes.data() + k * sizeof(T), sizeof(T));
        out[k] = static_cast<typename std::decay_t<decltype(out)>::value_type>(value);
    }
}

template <class Out>
Result<std::vector<Out>> convert(const ZarrData& data, const std::string& name) {
    std::vector<Out> out;
    const std::string& t = data.dtype;
    if (t == "|u1")
        widen<std::uint8_t>(data, out);
    else if (t == "|i1")
        widen<std::int8_t>(data, out);
    else if (t == "<i2")
        widen<std::int16_t>(data, out);
    else if (t == "<u2")
        widen<std::uint16_t>(data, out);
    else if (t == "<i4")
        widen<std::int32_t>(data, out);
    else if (t == "<u4")
        widen<std::uint32_t>(data, out);
    else if (t == "<i8")
        widen<std::int64_t>(data, out);
    else if (t == "<f4")
        widen<float>(data, out);
    else if (t == "<f8")
        widen<double>(data, out);
    else if (t == "|b1")
        widen<std::uint8_t>(data, out);
    else
        return Error{fmt::format("{}: dtype {} is not a number type armada reads", name, t)};
    return out;
}

}  // namespace

std::size_t ZarrData::row_size() const {
    return std::accumulate(shape.begin() + (shape.empty() ? 0 : 1), shape.end(), std::size_t{1}, std::multiplies<>());
}

Result<ZarrData> read_zarr_array(const std::string& directory) {
    const fs::path dir(directory);
    auto text = read_bytes(dir / ".zarray", std::uintmax_t{1} << 20);
    if (!text) {
        return Error{fmt::format("{}: not a zarr array (no readable .zarray: {})", directory, text.error().message)};
    }
    nlohmann::json meta = nlohmann::json::parse(text->begin(), text->end(), nullptr, false);
    if (meta.is_discarded() || !meta.is_object()) {
        return Error{fmt::format("{}/.zarray: not JSON", directory)};
    }
    const auto field = [&](const char* key) -> const nlohmann::json& {
        static const nlohmann::json missing;
        return meta.contains(key) ? meta[key] : missing;
    };
    if (field("zarr_format") != 2) {
        return Error{fmt::format("{}/.zarray: zarr_format is not 2", directory)};
    }
    if (!field("order").is_null() && field("order") != "C") {
        return Error{fmt::format("{}/.zarray: order {} (only C order is read)", directory, field("order").dump())};
    }
    if (!field("filters").is_null() && !(field("filters").is_array() && field("filters").empty())) {
        return Error{fmt::format("{}/.zarray: filters are not supported", directory)};
    }
    ZarrData data;
    try {
        data.dtype = field("dtype").get<std::string>();
        data.shape = field("shape").get<std::vector<std::size_t>>();
        const auto chunks = field("chunks").get<std::vector<std::size_t>>();
        if (data.shape.empty() || chunks.size() != data.shape.size() || chunks.front() == 0) {
            return Error{fmt::format("{}/.zarray: shape and chunks disagree", directory)};
        }
        for (std::size_t d = 1; d < chunks.size(); ++d) {
            if (chunks[d] != data.shape[d]) {
                return Error{fmt::format("{}/.zarray: chunked along axis {} (only whole rows per chunk are read)",
                                         directory, d)};
            }
        }
        if (data.dtype.size() < 3 || data.dtype[0] == '>') {
            return Error{
                fmt::format("{}/.zarray: dtype {} (only little-endian types are read)", directory, data.dtype)};
        }
        const std::size_t item = static_cast<std::size_t>(std::stoi(data.dtype.substr(2)));
        const std::string separator = meta.value("dimension_separator", std::string("."));
        const nlohmann::json fill = meta.value("fill_value", nlohmann::json(nullptr));
        const bool zero_fill = fill.is_null() || (fill.is_number() && fill.get<double>() == 0.0) ||
                               (fill.is_boolean() && !fill.get<bool>());
        const nlohmann::json& compressor = field("compressor");
        if (!compressor.is_null() && compressor.value("id", "") != "blosc") {
            return Error{fmt::format("{}/.zarray: compressor {} (raw or blosc chunks are read)", directory,
                                     compressor.value("id", "?"))};
        }
        std::size_t row_bytes = item, chunk_bytes = 0, total_bytes = 0;
        for (std::size_t d = 1; d < data.shape.size(); ++d) {
            if (__builtin_mul_overflow(row_bytes, data.shape[d], &row_bytes)) row_bytes = SIZE_MAX;
        }
        // Read whole into memory, as the .npy reader: a shape beyond 8 GiB is a broken header.
        constexpr std::size_t limit = std::size_t{8} << 30;
        if (row_bytes > limit || __builtin_mul_overflow(chunks.front(), row_bytes, &chunk_bytes) ||
            __builtin_mul_overflow(data.shape.front(), row_bytes, &total_bytes) || chunk_bytes > limit ||
            total_bytes > limit) {
            return Error{fmt::format("{}/.zarray: shape {} is too large to read", directory, field("shape").dump())};
        }
        const std::size_t rows = data.shape.front();
        data.bytes.assign(total_bytes, 0);  // a missing chunk holds the fill value: 0, checked below
        std::vector<std::uint8_t> unpacked(chunk_bytes);
        for (std::size_t c = 0; c * chunks.front() < rows; ++c) {
            std::string key = std::to_string(c);
            for (std::size_t d = 1; d < data.shape.size(); ++d) key += separator + "0";
            std::error_code ec;
            if (!fs::exists(dir / key, ec)) {
                if (!zero_fill) {
                    return Error{fmt::format("{}/{}: missing, and its fill_value {} is not read (only 0)", directory,
                                             key, fill.dump())};
                }
                continue;
            }
            auto packed = read_bytes(dir / key, chunk_bytes + BLOSC_MAX_OVERHEAD);
            if (!packed) return packed.error();
            const std::uint8_t* source = packed->data();
            if (!compressor.is_null()) {
                std::size_t expected = 0, compressed = 0, block = 0;
                if (packed->size() >= BLOSC_MIN_HEADER_LENGTH) {
                    blosc_cbuffer_sizes(packed->data(), &expected, &compressed, &block);
                }
                if (expected != chunk_bytes || compressed > packed->size() ||
                    blosc_decompress_ctx(packed->data(), unpacked.data(), unpacked.size(), 1) !=
                        static_cast<int>(chunk_bytes)) {
                    return Error{fmt::format("{}/{}: not a blosc chunk of {} bytes", directory, key, chunk_bytes)};
                }
                source = unpacked.data();
            } else if (packed->size() != chunk_bytes) {
                return Error{
                    fmt::format("{}/{}: {} bytes, a chunk holds {}", directory, key, packed->size(), chunk_bytes)};
            }
            const std::size_t first = c * chunk_bytes;
            std::memcpy(data.bytes.data() + first, source, std::min(chunk_bytes, data.bytes.size() - first));
        }
    } catch (const std::exception& error) {
        return Error{fmt::format("{}/.zarray: {}", directory, error.what())};
    }
    return data;
}

Result<std::vector<double>> to_doubles(const ZarrData& data, const std::string& name) {
    return convert<double>(data, name);
}

Result<std::vector<std::int64_t>> to_integers(const ZarrData& data, const std::string& name) {
    return convert<std::int64_t>(data, name);
}

}  // namespace armada::zarr
