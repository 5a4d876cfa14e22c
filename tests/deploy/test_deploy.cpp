// deploy/: the installer into a staging tree (idempotent, site files kept,
// uninstall), `systemd-analyze verify` on every unit it installs, and a fleet
// whose discovery goes through a local fast-discovery-server on loopback.

#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "domains.hpp"
#include "fleet_cell.hpp"
#include "process.hpp"

namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using armada::test::Process;
using armada::test::run_armada;

struct Staging {
    explicit Staging(const std::string& name) : root(armada::test::scratch_dir(name)) {}
    std::string root;
    std::vector<std::string> args() const {
        return {ARMADA_SOURCE_DIR "/deploy/install.sh",
                "--prefix",
                root + "/usr",
                "--sysconfdir",
                root + "/etc",
                "--localstatedir",
                root + "/var",
                "--build-dir",
                ARMADA_BUILD_DIR,
                "--no-system"};
    }
    int run(std::vector<std::string> extra = {}) const {
        auto a = args();
        a.insert(a.end(), extra.begin(), extra.end());
        Process p("/bin/bash", a);
        const auto code = p.wait(120s);
        REQUIRE(code.has_value());
        if (*code != 0)
            WARN("install.sh " << fmt::format("{}", fmt::join(extra, " ")) << ": " << p.stdout_text()
                               << p.stderr_text());
        return *code;
    }
};

// Every file under a folder with its last write time.
std::map<std::string, fs::file_time_type> tree(const std::string& root) {
    std::map<std::string, fs::file_time_type> files;
    for (const auto& entry : fs::recursive_directory_iterator(root)) {
        if (entry.is_regular_file()) files[entry.path().string()] = entry.last_write_time();
    }
    return files;
}

std::string text_of(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream out;
    out << in.rdbuf();
    return out.str();
}

}  // namespace

TEST_CASE("install.sh installs into a staging tree, twice without changes, keeps site files and uninstalls") {
    Staging s("deploy-install");
    REQUIRE(s.run() == 0);
    const std::string etc = s.root + "/etc/armada";
    const std::string units = s.root + "/usr/lib/systemd/system";
    for (const char* file :
         {"/usr/bin/armada", "/usr/share/armada/config/qos.xml", "/usr/share/armada/config/scenes/tabletop.xml",
          "/etc/armada/float.yaml", "/etc/armada/robot.yaml", "/etc/armada/loopback.xml",
          "/usr/lib/sysusers.d/armada.conf", "/usr/share/doc/armada/deploy.md",
          "/usr/lib/systemd/system/armada-robot@.service", "/usr/lib/systemd/system/armada-site-server.target"}) {
        CHECK(fs::exists(s.root + file));
    }
    // The units name this installation's paths.
    const std::string robot_unit = text_of(units + "/armada-robot@.service");
    CHECK_THAT(robot_unit,
               Catch::Contains("ExecStart=" + s.root + "/usr/bin/armada robot --config " + etc + "/robot-%i.yaml"));
    CHECK_THAT(robot_unit, Catch::Contains("Environment=ARMADA_CONFIG_DIR=" + etc));

    // A site edits its configuration; a second install changes nothing else and keeps the edit.
    std::ofstream(etc + "/float.yaml", std::ios::app) << "# site edit\n";
    const auto before = tree(s.root);
    REQUIRE(s.run() == 0);
    CHECK(tree(s.root) == before);
    CHECK_THAT(text_of(etc + "/float.yaml"), Catch::EndsWith("# site edit\n"));

    // The installed executable runs with the installed configuration.
    const auto check = run_armada({"config", "check", "float", etc + "/float.yaml"}, 30s, {"ARMADA_CONFIG_DIR=" + etc});
    CHECK(check.exit_code == 0);
    // The installed binary finds the MuJoCo scene it ships (the site folder does not copy it).
    Process demos(
        s.root + "/usr/bin/armada",
        {"sim", "demos", "--engine", "mujoco", "--task", "push", "--count", "1", "--output", s.root + "/demos"},
        {"ARMADA_CONFIG_DIR=" + etc});
    const auto demos_exit = demos.wait(120s);
    REQUIRE(demos_exit.has_value());
    INFO(demos.stderr_text());
    CHECK(*demos_exit == 0);
    CHECK(fs::exists(s.root + "/demos/episodes/episode_0000.json"));

    REQUIRE(s.run({"--uninstall"}) == 0);
    CHECK_FALSE(fs::exists(s.root + "/usr/bin/armada"));
    CHECK_FALSE(fs::exists(units + "/armada-float.service"));
    CHECK(fs::exists(etc + "/float.yaml"));  // the site's configuration stays
    REQUIRE(s.run() == 0);
    REQUIRE(s.run({"--uninstall", "--purge"}) == 0);
    CHECK_FALSE(fs::exists(etc));
    CHECK(s.run({"--uninstall"}) == 1);  // nothing left to remove, and it says so
}

TEST_CASE(
    "install-deps.sh's runtime set holds every package the executable and the Python module load, and no build tool") {
    const auto checked = armada::test::run_program(
        "/bin/bash",
        {ARMADA_SOURCE_DIR "/tests/deploy/check_runtime_deps.sh", ARMADA_SOURCE_DIR "/deploy/install-deps.sh",
         armada::test::armada_binary(), ARMADA_PYTHON_MODULE},
        60s);
    INFO(checked.out << checked.err);
    CHECK(checked.exit_code == 0);
    const auto unknown =
        armada::test::run_program("/bin/bash", {ARMADA_SOURCE_DIR "/deploy/install-deps.sh", "robots"}, 10s);
    CHECK(unknown.exit_code == 2);
    CHECK_THAT(unknown.err, Catch::Contains("unknown set 'robots' (runtime, build or all)"));
}

TEST_CASE("systemd-analyze verify passes on every installed unit") {
    Staging s("deploy-verify");
    REQUIRE(s.run() == 0);
    std::vector<std::string> args{"verify"};
    for (const auto& entry : fs::directory_iterator(s.root + "/usr/lib/systemd/system")) {
        args.push_back(entry.path().string());
    }
    REQUIRE(args.size() == 10);  // 6 services, 3 targets and the verb
    Process verify(ARMADA_SYSTEMD_ANALYZE, args);
    REQUIRE(verify.wait(120s) == 0);
    INFO(verify.stderr_text());
    CHECK(verify.stderr_text().empty());  // not a single warning
    CHECK(verify.stdout_text().empty());
}

TEST_CASE("a fleet discovers itself through a local fast-discovery-server, and nothing without it") {
    const int domain = armada::test::domain::discovery_server_fleet;
    const std::string dir = armada::test::scratch_dir("deploy-discovery-server");
    const std::string port = std::to_string(20000 + domain);
    const std::vector<std::string> env{"ROS_DISCOVERY_SERVER=127.0.0.1:" + port};
    auto server = std::make_unique<Process>("/usr/bin/fast-discovery-server",
                                            std::vector<std::string>{"-i", "0", "-l", "127.0.0.1", "-p", port});
    armada::test::write_fleet_cell(dir, domain, "loopback");
    const auto binary = armada::test::armada_binary();
    const std::string d = std::to_string(domain);
    Process service(binary, {"float", "serve", "--config", dir + "/float.yaml"}, env);
    Process dispatcher(binary, {"dispatch", "--config", dir + "/dispatch.yaml"}, env);
    Process op(binary, {"operator", "--headless", "--simulated", "--id", "op1", "--domain", d, "--profile", "loopback"},
               env);
    Process robot(
        binary,
        {"robot", "--id",      "r1",       "--task",      "pick_place", "--demos",         dir + "/demos", "--domain",
         d,       "--profile", "loopback", "--seed",      "100",        "--force-failure", "knock_over",   "--episodes",
         "1",     "--rate",    "20",       "--max-steps", "160",        "--json"},
        env);
    REQUIRE(robot.wait(150s) == 0);
    const auto summary = nlohmann::json::parse(robot.stdout_text());
    INFO(robot.stderr_text());
    CHECK(summary["alerts"] == 1);     // FLOAT saw its embeddings
    CHECK(summary["takeovers"] == 1);  // the dispatcher and the operator found it
    CHECK(summary["successes"] == 1);

    service.interrupt();
    dispatcher.interrupt();
    op.interrupt();
    CHECK(service.wait(30s) == 0);
    CHECK(dispatcher.wait(30s) == 0);

    // The self-check through the server passes; with the server gone, nothing is discovered.
    const std::vector<std::string> doctor{
        "doctor",    "--domain", std::to_string(armada::test::domain::discovery_server_doctor),
        "--profile", "loopback", "--json"};
    const auto through = run_armada(doctor, 120s, env);
    INFO(through.out << through.err);
    CHECK(through.exit_code == 0);
    server->interrupt();  // fast-discovery-server ignores SIGTERM
    REQUIRE(server->wait(20s).has_value());
    const auto alone = run_armada(doctor, 120s, env);
    CHECK(alone.exit_code == 1);
    CHECK(nlohmann::json::parse(alone.out)["ok"] == false);
}
