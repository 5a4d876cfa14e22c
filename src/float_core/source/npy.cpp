#include "armada/float_core/npy.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <regex>
#include <vector>

#include "armada/common/input_file.hpp"

namespace armada::float_core {

namespace {

constexpr char magic[] = "\x93NUMPY";
constexpr std::size_t magic_size = 6;
// A header larger than this is not an embedding file.
constexpr std::uint32_t max_header_bytes = 1 << 16;

Error npy_error(const std::string& path, const std::string& what) {
    return Error{fmt::format("{}: {}", path, what)};
}

struct Header {
    int item_bytes = 0;
    bool fortran_order = false;
    std::int64_t rows = 0;
    std::int64_t cols = 0;
};

Result<Header> parse_header(const std::string& path, const std::string& text) {
    Header header;
    std::smatch match;
    if (!std::regex_search(text, match, std::regex(R"('descr'\s*:\s*'([^']*)')"))) {
        return npy_error(path, "header has no 'descr' (not a NumPy array file?)");
    }
    const std::string descr = match[1];
    if (descr == "<f4") {
        header.item_bytes = 4;
    } else if (descr == "<f8") {
        header.item_bytes = 8;
    } else {
        return npy_error(path, fmt::format("dtype '{}' is not supported: expected float32 ('<f4') "
                                           "or float64 ('<f8')",
                                           descr));
    }
    if (!std::regex_search(text, match, std::regex(R"('fortran_order'\s*:\s*(True|False))"))) {
        return npy_error(path, "header has no 'fortran_order'");
    }
    header.fortran_order = match[1] == "True";
    if (!std::regex_search(text, match, std::regex(R"('shape'\s*:\s*\(([^)]*)\))"))) {
        return npy_error(path, "header has no 'shape'");
    }
    std::vector<std::int64_t> dims;
    const std::string shape = match[1];
    // Signed, and bounded before any allocation: a crafted header must not overflow or ask for the impossible.
    constexpr std::int64_t max_dim = std::int64_t{1} << 31;
    const std::regex number(R"(-?\d+)");
    for (auto it = std::sregex_iterator(shape.begin(), shape.end(), number); it != std::sregex_iterator(); ++it) {
        const std::string digits = it->str();
        if (digits.front() == '-' || digits.size() > 10 || std::stoll(digits) > max_dim) {
            return npy_error(path, fmt::format("shape ({}) has a negative or oversized dimension", shape));
        }
        dims.push_back(std::stoll(digits));
    }
    if (dims.size() != 2) {
        return npy_error(path, fmt::format("array has {} dimensions ({}); expected 2 (steps, "
                                           "embedding dimension)",
                                           dims.size(), shape));
    }
    header.rows = dims[0];
    header.cols = dims[1];
    if (header.rows == 0 || header.cols == 0) {
        return npy_error(path, fmt::format("array is empty (shape {} x {})", header.rows, header.cols));
    }
    return header;
}

}  // namespace

Result<NpyMatrix> read_npy(const std::string& path) {
    constexpr std::uintmax_t max_file_bytes = std::uintmax_t{8} << 30;
    if (auto size = input_file_size(path, max_file_bytes); !size) {
        return npy_error(path, size.error().message);
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return npy_error(path, "cannot open the file");
    }
    char prefix[magic_size + 2] = {};
    in.read(prefix, sizeof(prefix));
    if (!in || std::memcmp(prefix, magic, magic_size) != 0) {
        return npy_error(path, "not a .npy file (bad magic)");
    }
    const int major = static_cast<unsigned char>(prefix[magic_size]);
    std::uint32_t header_bytes = 0;
    if (major == 1) {
        unsigned char size[2];
        in.read(reinterpret_cast<char*>(size), 2);
        header_bytes = static_cast<std::uint32_t>(size[0] | (size[1] << 8));
    } else if (major == 2 || major == 3) {
        unsigned char size[4];
        in.read(reinterpret_cast<char*>(size), 4);
        header_bytes = static_cast<std::uint32_t>(size[0] | (size[1] << 8) | (size[2] << 16) |
                                                  (static_cast<std::uint32_t>(size[3]) << 24));
    } else {
        return npy_error(path, fmt::format("unsupported .npy format version {}", major));
    }
    if (!in || header_bytes > max_header_bytes) {
        return npy_error(path, "truncated or oversized header");
    }
    std::string text(header_bytes, '\0');
    in.read(text.data(), header_bytes);
    if (!in) {
        return npy_error(path, "truncated header");
    }
    auto header = parse_header(path, text);
    if (!header) {
        return header.error();
    }
    const auto rows = header->rows;
    const auto cols = header->cols;
    // Check the size against the file before allocating what the header claims (in 128 bits: no overflow).
    const auto needed = static_cast<unsigned __int128>(rows) * static_cast<std::uint64_t>(cols) *
                        static_cast<std::uint64_t>(header->item_bytes);
    const auto data_start = in.tellg();
    in.seekg(0, std::ios::end);
    const auto available = static_cast<std::uint64_t>(in.tellg() - data_start);
    in.seekg(data_start);
    if (available < needed) {
        return npy_error(path, fmt::format("truncated: shape {} x {} needs {} bytes of data, the "
                                           "file has {}",
                                           rows, cols, needed, available));
    }
    const std::uint64_t count = static_cast<std::uint64_t>(rows) * static_cast<std::uint64_t>(cols);
    NpyMatrix matrix(rows, cols);
    std::vector<char> raw(count * static_cast<std::uint64_t>(header->item_bytes));
    in.read(raw.data(), static_cast<std::streamsize>(raw.size()));
    for (std::uint64_t k = 0; k < count; ++k) {
        double value = 0.0;
        if (header->item_bytes == 4) {
            float item = 0.0F;
            std::memcpy(&item, raw.data() + k * 4, 4);
            value = item;
        } else {
            std::memcpy(&value, raw.data() + k * 8, 8);
        }
        const auto r =
            header->fortran_order ? static_cast<std::int64_t>(k % rows) : static_cast<std::int64_t>(k / cols);
        const auto c =
            header->fortran_order ? static_cast<std::int64_t>(k / rows) : static_cast<std::int64_t>(k % cols);
        if (!std::isfinite(value)) {
            return npy_error(path, fmt::format("non-finite value {} at row {}, column {}", value, r, c));
        }
        matrix(r, c) = value;
    }
    return matrix;
}

Result<void> write_npy(const std::string& path, const EmbeddingMatrix& matrix) {
    std::string header =
        fmt::format("{{'descr': '<f4', 'fortran_order': False, 'shape': ({}, {}), }}", matrix.rows(), matrix.cols());
    // Pad so that magic + version + length + header is a multiple of 64, ending in '\n'.
    const std::size_t preamble = magic_size + 2 + 2;
    while ((preamble + header.size() + 1) % 64 != 0) {
        header += ' ';
    }
    header += '\n';
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) {
        return npy_error(path, "cannot create the file");
    }
    out.write(magic, magic_size);
    const char version[2] = {1, 0};
    out.write(version, 2);
    const unsigned char size[2] = {static_cast<unsigned char>(header.size() & 0xff),
                                   static_cast<unsigned char>(header.size() >> 8)};
    out.write(reinterpret_cast<const char*>(size), 2);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    out.write(reinterpret_cast<const char*>(matrix.data()),
              static_cast<std::streamsize>(matrix.size() * sizeof(float)));
    if (!out) {
        return npy_error(path, "write failed (disk full?)");
    }
    return success();
}

}  // namespace armada::float_core
