#include "armada/common/input_file.hpp"

#include <fmt/format.h>

#include <filesystem>

namespace armada {

namespace fs = std::filesystem;

Result<std::uintmax_t> input_file_size(const std::string& path, std::uintmax_t max_bytes) {
    std::error_code error;
    const auto status = fs::status(path, error);
    if (error || !fs::exists(status)) {
        return Error{"cannot read the file (missing or not readable)"};
    }
    if (!fs::is_regular_file(status)) {
        return Error{"not a regular file"};
    }
    const auto size = fs::file_size(path, error);
    if (error) {
        return Error{fmt::format("cannot read its size: {}", error.message())};
    }
    if (size > max_bytes) {
        return Error{fmt::format("{} bytes, more than the {} this reader takes", size, max_bytes)};
    }
    return size;
}

}  // namespace armada
