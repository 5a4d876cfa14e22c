#pragma once

// A small filesystem the test makes for itself: a tmpfs of a few hundred KiB
// mounted in a mount namespace of this test process only (each TEST_CASE is
// its own process), so a write there runs out of space for real. Processes
// the test starts inherit the namespace; nothing is visible outside it and it
// goes away with the process.

#include <sched.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

namespace armada::test {

class SmallFilesystem {
public:
    // Mounted on <parent>/small; usable() false (with why()) where the
    // machine lets no test make a mount namespace.
    SmallFilesystem(const std::string& parent, std::size_t bytes) : path_(parent + "/small") {
        std::filesystem::create_directories(path_);
        if (::unshare(CLONE_NEWNS) != 0) {
            // Unprivileged: a user namespace of its own, where this process is
            // root, its own user mapped so the files it makes have an owner.
            const auto uid = ::getuid();
            const auto gid = ::getgid();
            if (::unshare(CLONE_NEWUSER | CLONE_NEWNS) != 0) {
                why_ = std::string("unshare: ") + std::strerror(errno);
                return;
            }
            if (!write_file("/proc/self/setgroups", "deny") ||
                !write_file("/proc/self/uid_map", "0 " + std::to_string(uid) + " 1") ||
                !write_file("/proc/self/gid_map", "0 " + std::to_string(gid) + " 1")) {
                why_ = std::string("mapping the user into its namespace: ") + std::strerror(errno);
                return;
            }
        }
        if (::mount("none", "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) {
            why_ = std::string("making / private: ") + std::strerror(errno);
            return;
        }
        const std::string options = "size=" + std::to_string(bytes) + ",mode=0755";
        if (::mount("tmpfs", path_.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, options.c_str()) != 0) {
            why_ = std::string("mounting a tmpfs: ") + std::strerror(errno);
            return;
        }
        usable_ = true;
    }

    bool usable() const { return usable_; }
    const std::string& why() const { return why_; }
    const std::string& path() const { return path_; }

private:
    static bool write_file(const std::string& path, const std::string& text) {
        std::FILE* file = std::fopen(path.c_str(), "w");
        if (file == nullptr) return false;
        const bool written = std::fputs(text.c_str(), file) >= 0;
        return std::fclose(file) == 0 && written;
    }

    std::string path_;
    std::string why_;
    bool usable_ = false;
};

}  // namespace armada::test
