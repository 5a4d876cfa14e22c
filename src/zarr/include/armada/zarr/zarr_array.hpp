#pragma once

// One zarr v2 array in a directory store, written row by row along the first
// axis: C order, chunks of whole rows, each chunk file Blosc-compressed
// (zstd, bit shuffle: numcodecs' Blosc codec) or raw; the last chunk padded
// with the fill value as zarr v2 stores edge chunks. .zarray is written when
// the array is closed, with the final shape.

#include <cstdint>
#include <string>
#include <vector>

#include "armada/common/result.hpp"

namespace armada::zarr {

enum class Compression { none, blosc_zstd };

class ZarrArray {
public:
    // dtype in numpy's notation: "|u1", "<f4", "<f8", "<i8".
    static Result<ZarrArray> create(const std::string& directory, const std::string& dtype,
                                    std::vector<std::size_t> row_shape, std::size_t chunk_rows,
                                    Compression compression);
    Result<void> append(const void* rows, std::size_t count);
    Result<void> close();
    std::size_t rows() const { return rows_; }

private:
    ZarrArray() = default;
    Result<void> write_chunk();

    std::string directory_, dtype_;
    std::vector<std::size_t> row_shape_;
    std::size_t item_size_ = 0, row_bytes_ = 0, chunk_rows_ = 0, rows_ = 0, chunks_written_ = 0;
    Compression compression_ = Compression::none;
    std::vector<std::uint8_t> chunk_;  // the rows of the open chunk
};

// A zarr group: the folder and its .zgroup, attributes (.zattrs) when given.
Result<void> create_group(const std::string& directory, const std::string& attributes_json = "");

}  // namespace armada::zarr

namespace armada::zarr {

// A whole zarr v2 array read back into memory: the reading side of ZarrArray,
// for arrays made by armada or by zarr-python (C order, no filters, chunks
// split along the first axis only, raw or Blosc-compressed chunks).
struct ZarrData {
    std::string dtype;                // numpy notation: "|u1", "<f4", "<f8", "<i8", ...
    std::vector<std::size_t> shape;   // [rows, ...]
    std::vector<std::uint8_t> bytes;  // C order, rows x row size
    std::size_t rows() const { return shape.empty() ? 0 : shape.front(); }
    std::size_t row_size() const;  // elements per row
};

Result<ZarrData> read_zarr_array(const std::string& directory);

// The array's values as doubles / integers, whatever its numeric dtype.
Result<std::vector<double>> to_doubles(const ZarrData& data, const std::string& name);
Result<std::vector<std::int64_t>> to_integers(const ZarrData& data, const std::string& name);

}  // namespace armada::zarr
