#include "process.hpp"

#include <catch2/catch.hpp>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

extern char** environ;

namespace armada::test {

namespace {

std::string read_file(const std::string& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

int next_process_number() {
    static int number = 0;
    return ++number;
}

}  // namespace

std::string armada_binary() {
    return ARMADA_BINARY;
}

std::string scratch_dir(const std::string& name) {
    const auto dir = std::filesystem::path(ARMADA_TEST_OUTPUT_DIR) / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir.string();
}

Process::Process(std::string program, std::vector<std::string> args, std::vector<std::string> env) {
    const auto logs = std::filesystem::path(ARMADA_TEST_OUTPUT_DIR) / "processes";
    std::filesystem::create_directories(logs);
    const std::string stem = (logs / (std::to_string(getpid()) + "-" + std::to_string(next_process_number()))).string();
    stdout_path_ = stem + ".out";
    stderr_path_ = stem + ".err";

    std::vector<std::string> argv_storage{program};
    argv_storage.insert(argv_storage.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& arg : argv_storage) {
        argv.push_back(arg.data());
    }
    argv.push_back(nullptr);

    // An override replaces the inherited variable: getenv returns the first of two with one name.
    const auto overridden = [&env](const std::string& entry) {
        const std::string name = entry.substr(0, entry.find('=') + 1);
        return std::any_of(env.begin(), env.end(), [&name](const std::string& e) { return e.rfind(name, 0) == 0; });
    };
    std::vector<std::string> env_storage;
    for (char** entry = environ; *entry != nullptr; ++entry) {
        if (!overridden(*entry)) env_storage.emplace_back(*entry);
    }
    env_storage.insert(env_storage.end(), env.begin(), env.end());
    std::vector<char*> envp;
    for (auto& entry : env_storage) {
        envp.push_back(entry.data());
    }
    envp.push_back(nullptr);

    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, stdout_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, stderr_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int rc = posix_spawn(&pid_, program.c_str(), &actions, nullptr, argv.data(), envp.data());
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) {
        FAIL("cannot start " << program << ": " << std::strerror(rc));
    }
}

Process::~Process() {
    if (running()) {
        ::kill(pid_, SIGKILL);
        int status = 0;
        waitpid(pid_, &status, 0);
    }
}

bool Process::running() {
    if (exit_code_) {
        return false;
    }
    int status = 0;
    const pid_t done = waitpid(pid_, &status, WNOHANG);
    if (done == pid_) {
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        return false;
    }
    return true;
}

std::optional<int> Process::wait(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (running()) {
        if (std::chrono::steady_clock::now() >= end) {
            return std::nullopt;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling a child's exit
    }
    return exit_code_;
}

void Process::terminate() {
    if (running()) {
        ::kill(pid_, SIGTERM);
    }
}

void Process::kill() {
    if (running()) {
        ::kill(pid_, SIGKILL);
        (void)wait(std::chrono::seconds(10));
    }
}

void Process::pause() {
    if (running()) {
        ::kill(pid_, SIGSTOP);
    }
}

void Process::resume() {
    if (running()) {
        ::kill(pid_, SIGCONT);
    }
}

void Process::interrupt() {
    if (running()) {
        ::kill(pid_, SIGINT);
    }
}

std::string Process::stdout_text() const {
    return read_file(stdout_path_);
}
std::string Process::stderr_text() const {
    return read_file(stderr_path_);
}

Completed run_program(const std::string& program, std::vector<std::string> args, std::chrono::milliseconds timeout,
                      std::vector<std::string> env) {
    Process process(program, std::move(args), std::move(env));
    const auto code = process.wait(timeout);
    if (!code) {
        FAIL(program << " did not finish within " << timeout.count() << " ms; stderr:\n" << process.stderr_text());
    }
    return {*code, process.stdout_text(), process.stderr_text()};
}

Completed run_armada(std::vector<std::string> args, std::chrono::milliseconds timeout, std::vector<std::string> env) {
    return run_program(armada_binary(), std::move(args), timeout, std::move(env));
}

}  // namespace armada::test
