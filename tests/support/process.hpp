#pragma once

// Starts real armada processes for integration tests: stdout and stderr go
// to files in the build tree, waits are bounded, and a process still running
// when its handle dies is killed (no orphan survives a failed test).

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace armada::test {

class Process {
public:
    // Runs `program args...` with extra "NAME=value" environment entries.
    Process(std::string program, std::vector<std::string> args, std::vector<std::string> env = {});
    ~Process();
    Process(const Process&) = delete;
    Process& operator=(const Process&) = delete;

    // The exit code, or nullopt if it was still running at the timeout.
    std::optional<int> wait(std::chrono::milliseconds timeout);
    void terminate();  // SIGTERM
    void interrupt();  // SIGINT
    void kill();       // SIGKILL, then reaps it
    void pause();      // SIGSTOP: a process that stalls (overloaded, swapped out)
    void resume();     // SIGCONT
    bool running();

    std::string stdout_text() const;
    std::string stderr_text() const;

private:
    int pid_ = -1;
    std::optional<int> exit_code_;
    std::string stdout_path_;
    std::string stderr_path_;
};

// The armada executable under test.
std::string armada_binary();

// Runs armada to completion and returns {exit code, stdout}; fails the test on timeout.
struct Completed {
    int exit_code;
    std::string out;
    std::string err;
};
Completed run_armada(std::vector<std::string> args, std::chrono::milliseconds timeout,
                     std::vector<std::string> env = {});
// Any program (a Python checker, say), the same way.
Completed run_program(const std::string& program, std::vector<std::string> args, std::chrono::milliseconds timeout,
                      std::vector<std::string> env = {});

// A fresh folder under the build tree's test output area.
std::string scratch_dir(const std::string& name);

}  // namespace armada::test
