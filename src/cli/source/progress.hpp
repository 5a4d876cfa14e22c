#pragma once

// Progress of long commands on stderr, only when stderr is a terminal (never
// in logs or under --json pipelines): "<label> done/total", redrawn at most
// five times a second and erased when the work ends.

#include <fmt/format.h>

#include <unistd.h>
#include <chrono>
#include <iostream>
#include <string>

namespace armada::cli {

class Progress {
public:
    Progress(std::string label, int total)
        : label_(std::move(label)), total_(total), enabled_(isatty(STDERR_FILENO) != 0) {}
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;

    void update(int done) {
        const auto now = std::chrono::steady_clock::now();
        if (!enabled_ || now - last_ < std::chrono::milliseconds(200)) {
            return;
        }
        last_ = now;
        std::cerr << fmt::format("\r{} {}/{}", label_, done, total_) << std::flush;
    }

    ~Progress() {
        if (enabled_) {
            std::cerr << "\r\033[K" << std::flush;
        }
    }

private:
    std::string label_;
    int total_;
    bool enabled_;
    std::chrono::steady_clock::time_point last_{};
};

}  // namespace armada::cli
