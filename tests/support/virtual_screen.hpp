#pragma once

// An X server without a screen (Xvfb) for tests of windows: its framebuffer
// read back as an image, keys sent through XTest (xdotool). The test target
// defines XVFB and XDOTOOL (the programs' paths).

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <thread>

#include "process.hpp"

namespace armada::test {

inline std::uint32_t big_endian(const unsigned char* p) {
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}

// Xvfb's screen, written as an XWD file (-fbdir).
class VirtualScreen {
public:
    explicit VirtualScreen(int display) : dir_(armada::test::scratch_dir(fmt::format("xvfb-{}", display))) {
        using namespace std::chrono_literals;
        name_ = fmt::format(":{}", display);
        server_ = std::make_unique<Process>(
            XVFB, std::vector<std::string>{name_, "-screen", "0", "1280x800x24", "-fbdir", dir_, "-nolisten", "tcp"});
        const auto until = std::chrono::steady_clock::now() + 20s;
        while (!std::filesystem::exists(dir_ + "/Xvfb_screen0") && std::chrono::steady_clock::now() < until) {
            std::this_thread::sleep_for(50ms);
        }
        REQUIRE(std::filesystem::exists(dir_ + "/Xvfb_screen0"));
    }

    const std::string& name() const { return name_; }

    cv::Mat capture() const {
        std::ifstream in(dir_ + "/Xvfb_screen0", std::ios::binary);
        std::vector<unsigned char> data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        REQUIRE(data.size() > 100);
        const std::uint32_t header = big_endian(&data[0]);
        const int width = static_cast<int>(big_endian(&data[16]));
        const int height = static_cast<int>(big_endian(&data[20]));
        const std::uint32_t bits_per_pixel = big_endian(&data[44]);
        const std::uint32_t bytes_per_line = big_endian(&data[48]);
        const std::uint32_t colours = big_endian(&data[76]);
        REQUIRE(bits_per_pixel == 32);
        const std::size_t offset = header + colours * 12;
        REQUIRE(data.size() >= offset + bytes_per_line * static_cast<std::size_t>(height));
        cv::Mat bgrx(height, width, CV_8UC4, data.data() + offset, bytes_per_line);
        cv::Mat bgr;
        cv::cvtColor(bgrx, bgr, cv::COLOR_BGRA2BGR);
        return bgr;
    }

    // Keys through the X server (XTest), into the window under the pointer, put at `at`.
    void press(const std::string& key, cv::Point at = {640, 400}) const {
        const auto result =
            std::system(fmt::format("DISPLAY={} {} mousemove {} {} key {}", name_, XDOTOOL, at.x, at.y, key).c_str());
        REQUIRE(result == 0);
    }

private:
    std::string dir_;
    std::string name_;
    std::unique_ptr<Process> server_;
};

// The screen once it shows what `shows` looks for, or the last capture at the timeout.
inline cv::Mat wait_for_screen(const VirtualScreen& screen, const std::function<bool(const cv::Mat&)>& shows,
                               std::chrono::seconds timeout) {
    using namespace std::chrono_literals;
    const auto until = std::chrono::steady_clock::now() + timeout;
    cv::Mat shot = screen.capture();
    while (!shows(shot) && std::chrono::steady_clock::now() < until) {
        std::this_thread::sleep_for(200ms);
        shot = screen.capture();
    }
    return shot;
}

}  // namespace armada::test
