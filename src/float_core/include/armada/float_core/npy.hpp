#pragma once

// Reading and writing 2-D .npy arrays (NumPy format 1.0-3.0): the lingua
// franca for expert embeddings produced by a Python policy.

#include <Eigen/Core>

#include <cstdint>
#include <span>
#include <string>

#include "armada/common/result.hpp"

namespace armada::float_core {

// Row-major: one row per step, as numpy stores a C-order (steps, d) array.
template <class Scalar>
using RowMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using EmbeddingMatrix = RowMatrix<float>;
// Values exactly as the file holds them (float32 files convert without loss).
using NpyMatrix = RowMatrix<double>;

// Step r of a (steps x d) embedding matrix, as the detectors take it.
inline std::span<const float> embedding_row(const EmbeddingMatrix& matrix, Eigen::Index r) {
    return {matrix.data() + r * matrix.cols(), static_cast<std::size_t>(matrix.cols())};
}

// Reads a 2-D little-endian float32 or float64 array (C or Fortran order).
// Errors name the file and what is wrong: not .npy, wrong dtype, not 2-D,
// empty, truncated, or a NaN/Inf at (row, column).
Result<NpyMatrix> read_npy(const std::string& path);

// Writes a C-order float32 array.
Result<void> write_npy(const std::string& path, const EmbeddingMatrix& matrix);

}  // namespace armada::float_core
