#pragma once

#include <cstddef>
#include <deque>
#include <set>
#include <string>

namespace armada {

// The newest `capacity` distinct strings, for "seen already" checks that
// must not grow with a long-running service's history.
class RecentSet {
public:
    explicit RecentSet(std::size_t capacity) : capacity_(capacity) {}

    void insert(const std::string& value) {
        if (!values_.insert(value).second) {
            return;
        }
        order_.push_back(value);
        if (order_.size() > capacity_) {
            values_.erase(order_.front());
            order_.pop_front();
        }
    }
    bool contains(const std::string& value) const { return values_.contains(value); }
    std::size_t size() const { return values_.size(); }

private:
    std::size_t capacity_;
    std::set<std::string> values_;
    std::deque<std::string> order_;  // oldest first
};

}  // namespace armada
