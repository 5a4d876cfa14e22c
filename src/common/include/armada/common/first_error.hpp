#pragma once

// The first failure among several results: entities created one after the
// other, samples written in a batch.
//
//   if (auto created = first_error(writer_a, writer_b, reader); !created) return created.error();

#include "armada/common/result.hpp"

namespace armada {

template <class... Results>
Result<void> first_error(const Results&... results) {
    Result<void> first = success();
    const auto keep = [&first](const auto& result) {
        if (first && !result) first = result.error();
    };
    (keep(results), ...);
    return first;
}

// Collects results as they come and keeps the first failure.
class FirstError {
public:
    template <class R>
    void keep(const R& result) {
        if (first_ && !result) first_ = result.error();
    }
    const Result<void>& result() const { return first_; }

private:
    Result<void> first_ = success();
};

}  // namespace armada
