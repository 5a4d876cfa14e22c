#include "armada/float_core/expert_library.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

namespace armada::float_core {

Result<ExpertLibrary> ExpertLibrary::from_matrices(const std::vector<NpyMatrix>& demos,
                                                   const std::vector<std::string>& names) {
    if (demos.empty()) {
        return Error{"expert library has no demonstrations"};
    }
    const auto dimension = demos.front().cols();
    Eigen::Index total_rows = 0;
    for (std::size_t n = 0; n < demos.size(); ++n) {
        if (demos[n].rows() == 0 || demos[n].cols() == 0) {
            return Error{fmt::format("{}: demonstration is empty", names[n])};
        }
        if (demos[n].cols() != dimension) {
            return Error{fmt::format("{}: embedding dimension {} differs from {} ({})", names[n], demos[n].cols(),
                                     dimension, names.front())};
        }
        total_rows += demos[n].rows();
    }
    ExpertLibrary library;
    library.rows_double_.resize(total_rows, dimension);
    int offset = 0;
    for (std::size_t n = 0; n < demos.size(); ++n) {
        const auto& demo = demos[n];
        for (Eigen::Index r = 0; r < demo.rows(); ++r) {
            if (!demo.row(r).allFinite()) {
                return Error{fmt::format("{}: non-finite value in row {}", names[n], r)};
            }
            const double norm = demo.row(r).norm();
            if (!(norm > 0.0)) {
                return Error{fmt::format("{}: row {} is a zero vector (cosine undefined)", names[n], r)};
            }
            library.rows_double_.row(offset + r) = demo.row(r) / norm;
        }
        library.experts_.push_back({names[n], static_cast<int>(demo.rows()), offset});
        library.max_length_ = std::max(library.max_length_, static_cast<int>(demo.rows()));
        offset += static_cast<int>(demo.rows());
    }
    library.rows_ = library.rows_double_.cast<float>();
    return library;
}

Result<ExpertLibrary> ExpertLibrary::load(const std::string& folder) {
    namespace fs = std::filesystem;
    std::error_code error;
    if (!fs::is_directory(folder, error)) {
        return Error{fmt::format("{}: expert library folder does not exist", folder)};
    }
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(folder, error)) {
        if (entry.is_regular_file() && entry.path().extension() == ".npy") {
            files.push_back(entry.path());
        }
    }
    if (error) {
        return Error{fmt::format("{}: cannot list the folder: {}", folder, error.message())};
    }
    if (files.empty()) {
        return Error{fmt::format("{}: no .npy demonstrations in the folder", folder)};
    }
    std::sort(files.begin(), files.end());
    std::vector<NpyMatrix> demos;
    std::vector<std::string> names;
    for (const auto& file : files) {
        auto demo = read_npy(file.string());
        if (!demo) {
            return demo.error();
        }
        demos.push_back(std::move(demo).value());
        names.push_back(file.string());
    }
    auto library = from_matrices(demos, names);
    if (library) {
        library->source_ = folder;
    }
    return library;
}

}  // namespace armada::float_core
