// Recorder throughput: R robots' Observations (side and wrist JPEG of a given
// size) at H Hz into `armada record` (a child process), for S seconds. In the
// same run, a bare reader in this process counts what DDS delivered: the
// baseline the recording is held against. Reports published, delivered to the
// bare reader, recorded (read back from the MCAP file), drops and MB/s; with
// --views both, the same without and with the Foxglove views, and their ratio.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

#include "armada/common/clock.hpp"
#include "armada/common/logging.hpp"
#include "armada/common/process.hpp"
#include "armada/dds/participant.hpp"
#include "armada/mcap/mcap.hpp"

namespace {

namespace msg = armada::msg;

msg::CompressedImage image(std::size_t bytes, std::uint32_t seed) {
    msg::CompressedImage img;
    img.width(640);
    img.height(480);
    img.format("jpeg");
    // JPEG does not compress further: random bytes are the honest stand-in.
    std::mt19937 rng(seed);
    std::vector<std::uint8_t> data(bytes);
    for (auto& byte : data) byte = static_cast<std::uint8_t>(rng());
    img.data(std::move(data));
    return img;
}

// User and system CPU time of a process so far (/proc/<pid>/stat fields 14 and 15).
double cpu_seconds(pid_t pid) {
    std::ifstream in(fmt::format("/proc/{}/stat", pid));
    std::string stat;
    std::getline(in, stat);
    std::istringstream fields(stat.substr(stat.rfind(')') + 2));
    std::string field;
    double ticks = 0;
    for (int n = 3; fields >> field && n <= 15; ++n) {
        if (n >= 14) ticks += std::stod(field);
    }
    return ticks / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"armada record throughput against a bare DDS reader"};
    int robots = 10;
    double rate_hz = 30.0;
    int image_kb = 30;
    double seconds = 20.0;
    int domain = 224;
    std::string output = "record-bench";
    std::string compression = "zstd";
    std::string views_mode = "on";
    bool json = false;
    app.add_option("--robots", robots)->capture_default_str();
    app.add_option("--rate", rate_hz, "Observations per robot per second (each with two images)")
        ->capture_default_str();
    app.add_option("--image-kb", image_kb, "JPEG size per camera")->capture_default_str();
    app.add_option("--seconds", seconds)->capture_default_str();
    app.add_option("--domain", domain)->capture_default_str();
    app.add_option("--output", output)->capture_default_str();
    app.add_option("--compression", compression, "The recorder's chunk compression: zstd or none")
        ->check(CLI::IsMember({"zstd", "none"}))
        ->capture_default_str();
    app.add_option("--views", views_mode,
                   "The recorder's Foxglove views: on, off, or both (off, then on, and their ratio)")
        ->check(CLI::IsMember({"on", "off", "both"}))
        ->capture_default_str();
    app.add_flag("--json", json);
    CLI11_PARSE(app, argc, argv);
    armada::logging::init({"record_bench", "", spdlog::level::info});
    std::filesystem::remove_all(output);

    auto participant = armada::dds::Participant::create({domain, "loopback", "record bench"});
    if (!participant) {
        spdlog::error("{}", participant.error().message);
        return 1;
    }
    std::atomic<std::uint64_t> delivered{0};
    armada::dds::ReaderOptions<msg::Observation> options;
    options.on_sample = [&](const msg::Observation&, const eprosima::fastdds::dds::SampleInfo& info) {
        if (info.valid_data) ++delivered;
    };
    auto bare = participant.value()->create_reader<msg::Observation>(std::move(options));
    if (!bare) {
        spdlog::error("cannot create the bench's reader");
        return 1;
    }
    // One recorder run: the same observations, the recorder with or without its Foxglove views.
    const auto run = [&](bool views) -> std::optional<nlohmann::json> {
        const std::string folder = output + (views ? "/views" : "/raw");
        delivered = 0;
        const std::string config = output + ".yaml";
        std::ofstream(config) << "compression: " << compression << "\n";
        std::vector<std::string> args{"record",
                                      "--config",
                                      config,
                                      "--output",
                                      folder,
                                      "--topics",
                                      "armada/observation",
                                      "--domain",
                                      std::to_string(domain),
                                      "--profile",
                                      "loopback",
                                      "--json"};
        if (!views) args.push_back("--no-foxglove");
        // A writer of its own, so the last run's recorder is not counted as matched.
        auto writer = participant.value()->create_writer<msg::Observation>();
        if (!writer) {
            spdlog::error("cannot create the bench's writer");
            return std::nullopt;
        }
        auto recorder = armada::spawn_process(ARMADA_BINARY, args);
        if (!recorder || !writer->wait_for_matched(2, std::chrono::seconds(30))) {
            spdlog::error("the recorder did not come up");
            return std::nullopt;
        }
        // Matched on the writer's side can precede the reader's: best-effort samples
        // sent in between are lost by design. Give discovery a second (a bench, not a test).
        std::this_thread::sleep_for(std::chrono::seconds(1));
        std::vector<msg::Observation> samples(static_cast<std::size_t>(robots));
        for (int r = 0; r < robots; ++r) {
            auto& o = samples[static_cast<std::size_t>(r)];
            o.robot_id(fmt::format("robot_{}", r));
            o.side_cam(image(static_cast<std::size_t>(image_kb) * 1024, static_cast<std::uint32_t>(r)));
            o.wrist_cam(image(static_cast<std::size_t>(image_kb) * 1024, static_cast<std::uint32_t>(r + 100)));
        }
        const double cpu_before = cpu_seconds(recorder.value());
        const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(1.0 / rate_hz));
        const auto began = std::chrono::steady_clock::now();
        auto next = began;
        std::uint64_t published = 0;
        std::uint32_t step = 0;
        while (std::chrono::steady_clock::now() - began < std::chrono::duration<double>(seconds)) {
            ++step;
            std::uint32_t seed = step * 1000;
            for (auto& o : samples) {
                o.step(step);
                // Every frame new, as a camera's are: repeated bytes would compress like no video does.
                o.side_cam(image(static_cast<std::size_t>(image_kb) * 1024, ++seed));
                o.wrist_cam(image(static_cast<std::size_t>(image_kb) * 1024, ++seed));
                o.stamp_ns(armada::now_ns());
                if (writer->write(o)) ++published;
            }
            next += period;
            std::this_thread::sleep_until(next);
        }
        std::this_thread::sleep_for(std::chrono::seconds(1));  // the last samples in flight (a bench, not a test)
        const double busy = (cpu_seconds(recorder.value()) - cpu_before) /
                            std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
        ::kill(recorder.value(), SIGINT);
        int status = 0;
        ::waitpid(recorder.value(), &status, 0);
        // The observations recorded (not the views beside them), and the files' size.
        std::uint64_t recorded = 0, view_messages = 0, bytes = 0;
        for (const auto& entry : std::filesystem::directory_iterator(folder)) {
            std::map<std::uint16_t, bool> is_observation;
            armada::mcap::Visitor count;
            count.on_channel = [&](const armada::mcap::ChannelInfo& c) {
                is_observation[c.id] = c.topic == "armada/observation";
            };
            count.on_message = [&](const armada::mcap::MessageView& m) {
                ++(is_observation[m.channel_id] ? recorded : view_messages);
            };
            if (auto read = armada::mcap::read_stream(entry.path().string(), count); !read) {
                spdlog::error("{}", read.error().message);
                return std::nullopt;
            }
            bytes += std::filesystem::file_size(entry.path());
        }
        const double payload_mb_s = static_cast<double>(published) * 2 * image_kb / 1024.0 / seconds;
        return nlohmann::json{
            {"foxglove_views", views},
            {"robots", robots},
            {"rate_hz", rate_hz},
            {"image_kb", image_kb},
            {"seconds", seconds},
            {"published", published},
            {"bare_reader_received", delivered.load()},
            {"recorded", recorded},
            {"view_messages", view_messages},
            {"recorded_share_of_bare",
             delivered > 0 ? static_cast<double>(recorded) / static_cast<double>(delivered.load()) : 0.0},
            {"offered_mb_per_s", payload_mb_s},
            {"file_mb", static_cast<double>(bytes) / 1e6},
            {"recorder_cpu_share", busy},
            {"recorder_exit", WIFEXITED(status) ? WEXITSTATUS(status) : -1}};
    };
    nlohmann::json results = nlohmann::json::array();
    for (const bool views : std::vector<bool>(views_mode == "both" ? std::vector<bool>{false, true}
                                              : views_mode == "on" ? std::vector<bool>{true}
                                                                   : std::vector<bool>{false})) {
        auto result = run(views);
        if (!result) return 1;
        results.push_back(*result);
        if (!json) {
            const auto& r = *result;
            std::cout << fmt::format(
                "{} robots x {} Hz x 2 x {} KiB = {:.1f} MB/s offered for {} s, Foxglove views {}: published {}, "
                "bare reader {}, recorded {} ({:.4f} of the bare reader), {} view messages, file {:.1f} MB, "
                "recorder CPU {:.0f} % of a core\n",
                robots, rate_hz, image_kb, r["offered_mb_per_s"].get<double>(), seconds, views ? "on" : "off",
                r["published"].get<std::uint64_t>(), r["bare_reader_received"].get<std::uint64_t>(),
                r["recorded"].get<std::uint64_t>(), r["recorded_share_of_bare"].get<double>(),
                r["view_messages"].get<std::uint64_t>(), r["file_mb"].get<double>(),
                r["recorder_cpu_share"].get<double>() * 100);
        }
    }
    if (results.size() == 2 && !json) {
        std::cout << fmt::format("views on / off: file {:.2f}x, recorder CPU {:.2f}x\n",
                                 results[1]["file_mb"].get<double>() / results[0]["file_mb"].get<double>(),
                                 results[1]["recorder_cpu_share"].get<double>() /
                                     std::max(1e-9, results[0]["recorder_cpu_share"].get<double>()));
    }
    if (json) std::cout << (results.size() == 1 ? results[0] : results).dump(2) << '\n';
    return 0;
}
