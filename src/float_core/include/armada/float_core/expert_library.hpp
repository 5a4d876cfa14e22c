#pragma once

// The expert demonstrations of one (task, policy version): embeddings of every
// step, normalised once for the 1 - cos cost.

#include <memory>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/float_core/npy.hpp"

namespace armada::float_core {

struct ExpertInfo {
    std::string name;   // file name, or a given label
    int length = 0;     // steps of the demonstration
    int first_row = 0;  // offset of its rows in ExpertLibrary::rows()
};

// Demonstrations are padded to L = the longest length by repeating their last
// embedding. The repeated rows are identical, so the solver keeps them as one
// row of weight (L - length + 1) / L: the same transport problem, fewer rows.
class ExpertLibrary {
public:
    // Every *.npy file of `folder`, in file-name order.
    static Result<ExpertLibrary> load(const std::string& folder);
    // From matrices already in memory (simulation, tests); names label errors.
    static Result<ExpertLibrary> from_matrices(const std::vector<NpyMatrix>& demos,
                                               const std::vector<std::string>& names);

    std::size_t size() const { return experts_.size(); }
    int dimension() const { return static_cast<int>(rows_.cols()); }
    int max_length() const { return max_length_; }
    const ExpertInfo& expert(std::size_t n) const { return experts_[n]; }
    // Every demonstration's unit-norm rows, stacked: one product gives all
    // costs. float for the fast path, double for the reference path.
    template <class Scalar>
    const RowMatrix<Scalar>& rows() const {
        if constexpr (sizeof(Scalar) == 4) {
            return rows_;
        } else {
            return rows_double_;
        }
    }
    const std::string& source() const { return source_; }

private:
    std::vector<ExpertInfo> experts_;
    EmbeddingMatrix rows_;
    NpyMatrix rows_double_;
    int max_length_ = 0;
    std::string source_;
};

}  // namespace armada::float_core
