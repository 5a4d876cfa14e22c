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
          "/usr/" ARMADA_INSTALL_LIBDIR "/armada/armada-console.so",
          "/usr/" ARMADA_INSTALL_LIBDIR "/armada/armada-torch.so", "/usr/lib/systemd/system/armada-robot@.service",
          "/usr/lib/systemd/system/armada-site-server.target"}) {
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
    "install-deps.sh's runtime set holds what the executable and the Python module load and no build tool, LibTorch or "
    "window toolkit, the torch and operator sets what their modules load") {
    const auto checked = armada::test::run_program(
        "/bin/bash",
        {ARMADA_SOURCE_DIR "/tests/deploy/check_runtime_deps.sh", ARMADA_SOURCE_DIR "/deploy/install-deps.sh",
         "runtime", armada::test::armada_binary(), ARMADA_PYTHON_MODULE, "--set", "operator", ARMADA_CONSOLE_MODULE,
         "--set", "torch", ARMADA_TORCH_MODULE},
        60s);
    INFO(checked.out << checked.err);
    CHECK(checked.exit_code == 0);
    const auto unknown =
        armada::test::run_program("/bin/bash", {ARMADA_SOURCE_DIR "/deploy/install-deps.sh", "robots"}, 10s);
    CHECK(unknown.exit_code == 2);
    CHECK_THAT(unknown.err, Catch::Contains("unknown set 'robots' (runtime, torch, operator, build or all)"));
}

namespace {

// A package's control field and its file list.
std::string deb_field(const std::string& deb, const std::string& field) {
    const auto shown = armada::test::run_program("/usr/bin/dpkg-deb", {"--field", deb, field}, 30s);
    REQUIRE(shown.exit_code == 0);
    return shown.out;
}
std::string deb_contents(const std::string& deb) {
    const auto listed = armada::test::run_program("/usr/bin/dpkg-deb", {"--contents", deb}, 30s);
    REQUIRE(listed.exit_code == 0);
    return listed.out;
}
// The package of that name in a folder (its version and architecture are the build's).
std::string deb_named(const std::string& dir, const std::string& name) {
    for (const auto& entry : fs::directory_iterator(dir)) {
        const std::string file = entry.path().filename().string();
        if (file.rfind(name + "_", 0) == 0 && entry.path().extension() == ".deb") return entry.path().string();
    }
    FAIL("no package " << name << " in " << dir);
    return {};
}
void deb_extract(const std::string& deb, const std::string& root) {
    REQUIRE(armada::test::run_program("/usr/bin/dpkg-deb", {"--extract", deb, root}, 60s).exit_code == 0);
    REQUIRE(armada::test::run_program("/usr/bin/dpkg-deb", {"--control", deb, root + "/DEBIAN"}, 30s).exit_code == 0);
}

}  // namespace

TEST_CASE("the Debian packages split by role: a robot PC's armada pulls in no LibTorch or window toolkit") {
    const std::string dir = armada::test::scratch_dir("deploy-packages");
    const auto made =
        armada::test::run_program(ARMADA_CPACK, {"--config", ARMADA_BUILD_DIR "/CPackConfig.cmake", "-B", dir}, 280s);
    INFO(made.out << made.err);
    REQUIRE(made.exit_code == 0);
    const std::string version = ARMADA_VERSION;
    const std::string runtime = deb_named(dir, "armada");
    const std::string torch_deb = deb_named(dir, "armada-torch");
    const std::string operator_deb = deb_named(dir, "armada-operator");
    const std::string dev = deb_named(dir, "armada-dev");
    // The packages install under the build's prefix (/usr/local here, /usr for distribution packages).
    const std::string prefix = ARMADA_INSTALL_PREFIX;
    const std::string modules = prefix + "/" ARMADA_INSTALL_LIBDIR "/armada";

    // What each role installs, by its Depends and all they depend on in turn: the robot's none of LibTorch,
    // highgui, Qt, spacenavd's client or a -dev package.
    const std::string robot_depends = deb_field(runtime, "Depends");
    CHECK_THAT(robot_depends, Catch::Contains("libfastrtps2.9") && Catch::Contains("libmujoco2.2.2"));
    std::vector<std::string> closure_args{"depends",        "--recurse",   "--no-recommends", "--no-suggests",
                                          "--no-conflicts", "--no-breaks", "--no-replaces",   "--no-enhances"};
    std::istringstream listed(robot_depends);
    for (std::string package; std::getline(listed, package, ',');) {
        package.erase(0, package.find_first_not_of(" \n"));
        package.erase(package.find_last_not_of(" \n") + 1);
        closure_args.push_back(package);
    }
    const auto closure = armada::test::run_program("/usr/bin/apt-cache", closure_args, 60s);
    REQUIRE(closure.exit_code == 0);
    CHECK_THAT(closure.out, Catch::Contains("libfastrtps2.9"));
    for (const char* left_out : {"libtorch", "highgui", "libqt5", "libspnav", "-dev\n", "xvfb", "catch2", "chromium"}) {
        CHECK_THAT(closure.out, !Catch::Contains(left_out));
    }
    CHECK_THAT(deb_field(torch_deb, "Description"), Catch::StartsWith("ARMADA learned policy engine"));
    CHECK_THAT(deb_field(runtime, "Description"), Catch::StartsWith("ARMADA fleet services"));
    CHECK_THAT(deb_field(torch_deb, "Depends"),
               Catch::Contains("armada (= " + version + ")") && Catch::Contains("libtorch1.13"));
    CHECK_THAT(deb_field(operator_deb, "Depends"),
               Catch::Contains("armada (= " + version + ")") && Catch::Contains("libopencv-highgui406"));
    CHECK_THAT(deb_field(dev, "Depends"),
               Catch::Contains("armada (= " + version + ")") && Catch::Contains("libfastrtps-dev"));

    const std::string robot_files = deb_contents(runtime);
    for (const char* file : {"/bin/armada", "/share/armada/config/qos.xml", "/lib/sysusers.d/armada.conf",
                             "/lib/systemd/system/armada-robot@.service", "/share/doc/armada/LICENSE",
                             "/" ARMADA_PYTHON_INSTALL_DIR "/armada"}) {
        CHECK_THAT(robot_files, Catch::Contains("." + prefix + file));
    }
    CHECK_THAT(robot_files, !Catch::Contains("armada-console.so") && !Catch::Contains("armada-torch.so") &&
                                !Catch::Contains(".a\n") && !Catch::Contains("/include/"));
    CHECK_THAT(deb_contents(torch_deb), Catch::Contains("." + modules + "/armada-torch.so"));
    CHECK_THAT(deb_contents(operator_deb),
               Catch::Contains("." + modules + "/armada-console.so") &&
                   Catch::Contains("." + prefix + "/share/applications/armada-operator.desktop"));
    CHECK_THAT(deb_contents(dev),
               Catch::Contains("." + prefix + "/" ARMADA_INSTALL_LIBDIR "/cmake/armada/armadaConfig.cmake") &&
                   Catch::Contains("." + prefix + "/include/armada/dds/participant.hpp") &&
                   Catch::Contains("." + prefix + "/share/armada/idl/fleet.idl"));

    // A robot PC: the package unpacked, its postinst run (dpkg --root's way), the executable working.
    const std::string root = dir + "/root";
    deb_extract(runtime, root);
    const std::vector<std::string> in_root{"DPKG_ROOT=" + root};
    const auto configured =
        armada::test::run_program("/bin/sh", {root + "/DEBIAN/postinst", "configure"}, 60s, in_root);
    INFO(configured.out << configured.err);
    REQUIRE(configured.exit_code == 0);
    CHECK(fs::exists(root + "/etc/armada/robot.yaml"));
    CHECK(fs::exists(root + "/var/lib/armada"));
    CHECK_THAT(text_of(root + "/etc/passwd"), Catch::Contains("armada:x:"));
    std::ofstream(root + "/etc/armada/robot.yaml", std::ios::app) << "# site edit\n";
    REQUIRE(armada::test::run_program("/bin/sh", {root + "/DEBIAN/postinst", "configure"}, 60s, in_root).exit_code ==
            0);
    CHECK_THAT(text_of(root + "/etc/armada/robot.yaml"), Catch::EndsWith("# site edit\n"));  // an upgrade keeps it

    const std::string armada = root + prefix + "/bin/armada";
    // The units name the package's executable.
    CHECK_THAT(text_of(root + prefix + "/lib/systemd/system/armada-robot@.service"),
               Catch::Contains("ExecStart=" + prefix + "/bin/armada robot --config /etc/armada/robot-%i.yaml"));
    const std::vector<std::string> site{"ARMADA_CONFIG_DIR=" + root + "/etc/armada"};
    const auto check =
        armada::test::run_program(armada, {"config", "check", "robot", root + "/etc/armada/robot.yaml"}, 30s, site);
    INFO(check.err);
    CHECK(check.exit_code == 0);
    // `import armada` from the package, by the interpreter it was built for.
    const auto imported =
        armada::test::run_program("/usr/bin/python3", {"-c", "import armada; print(armada.__file__)"}, 30s,
                                  {"PYTHONPATH=" + root + prefix + "/" ARMADA_PYTHON_INSTALL_DIR});
    INFO(imported.err);
    CHECK(imported.exit_code == 0);
    CHECK_THAT(imported.out, Catch::StartsWith(root + prefix));
    auto with_display = site;
    with_display.push_back("DISPLAY=:1");
    const auto no_console = armada::test::run_program(armada, {"operator", "--id", "op"}, 30s, with_display);
    CHECK(no_console.exit_code == 1);
    CHECK_THAT(no_console.err, Catch::Contains("the window apps: not installed here") &&
                                   Catch::Contains("install the armada-operator package"));
    const auto no_torch = armada::test::run_program(armada, {"policy", "info", root + "/policy.pt"}, 30s, site);
    CHECK(no_torch.exit_code != 0);
    CHECK_THAT(no_torch.err, Catch::Contains("LibTorch's policy engine: not installed here") &&
                                 Catch::Contains("install the armada-torch package"));

    // The modules' packages beside it: LibTorch's engine loads (and finds no such file), the console loads (and,
    // with no display here, says so).
    deb_extract(torch_deb, root);
    const auto with_torch = armada::test::run_program(armada, {"policy", "info", root + "/policy.pt"}, 30s, site);
    CHECK(with_torch.exit_code == 2);
    CHECK_THAT(with_torch.err, Catch::Contains("policy.pt: no such policy file"));
    // Another library in the module's place is refused, named.
    deb_extract(operator_deb, root);
    fs::copy_file(root + modules + "/armada-console.so", root + modules + "/armada-torch.so",
                  fs::copy_options::overwrite_existing);
    const auto impostor = armada::test::run_program(armada, {"policy", "info", root + "/policy.pt"}, 30s, site);
    CHECK(impostor.exit_code != 0);
    CHECK_THAT(impostor.err,
               Catch::Contains("is not armada's module for LibTorch's policy engine (no armada_torch_module)"));
    auto no_display = site;
    no_display.push_back("DISPLAY=");
    const auto console = armada::test::run_program(armada, {"operator", "--id", "op"}, 30s, no_display);
    CHECK(console.exit_code == 1);
    CHECK_THAT(console.err, Catch::Contains("no display (DISPLAY is not set)"));

    // purge takes the site's files and data; remove keeps them.
    REQUIRE(armada::test::run_program("/bin/sh", {root + "/DEBIAN/postrm", "remove"}, 30s, in_root).exit_code == 0);
    CHECK(fs::exists(root + "/etc/armada/robot.yaml"));
    REQUIRE(armada::test::run_program("/bin/sh", {root + "/DEBIAN/postrm", "purge"}, 30s, in_root).exit_code == 0);
    CHECK_FALSE(fs::exists(root + "/etc/armada"));
    CHECK_FALSE(fs::exists(root + "/var/lib/armada"));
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
