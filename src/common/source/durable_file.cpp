#include "armada/common/durable_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace armada {

namespace {

std::string errno_text() {
    return std::strerror(errno);
}

}  // namespace

int write_fully(int fd, const void* data, std::size_t size) {
    const auto* bytes = static_cast<const char*>(data);
    while (size > 0) {
        const ssize_t written = ::write(fd, bytes, size);
        if (written < 0) {
            if (errno == EINTR) {
                continue;
            }
            return errno;
        }
        bytes += written;
        size -= static_cast<std::size_t>(written);
    }
    return 0;
}

Result<void> sync_file(int fd, const std::string& path) {
    while (::fsync(fd) != 0) {
        if (errno != EINTR) {
            return Error{fmt::format("{}: cannot sync to disk: {}", path, errno_text())};
        }
    }
    return success();
}

Result<void> sync_directory(const std::string& directory) {
    const std::string folder = directory.empty() ? "." : directory;
    const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) {
        return Error{fmt::format("{}: cannot open the folder to sync it: {}", folder, errno_text())};
    }
    auto synced = sync_file(fd, folder);
    ::close(fd);
    return synced;
}

Result<void> write_file_durably(const std::string& path, std::string_view bytes) {
    const std::string temporary = path + ".tmp";
    const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
        return Error{fmt::format("{}: cannot create: {}", temporary, errno_text())};
    }
    const auto fail = [&](std::string message) -> Result<void> {
        ::close(fd);
        ::unlink(temporary.c_str());
        return Error{std::move(message)};
    };
    if (const int error = write_fully(fd, bytes.data(), bytes.size()); error != 0) {
        return fail(fmt::format("{}: cannot write: {}", temporary, std::strerror(error)));
    }
    if (auto synced = sync_file(fd, temporary); !synced) {
        return fail(synced.error().message);
    }
    if (::close(fd) != 0) {
        const std::string cause = errno_text();
        ::unlink(temporary.c_str());
        return Error{fmt::format("{}: cannot close: {}", temporary, cause)};
    }
    if (::rename(temporary.c_str(), path.c_str()) != 0) {
        const std::string message = fmt::format("{}: cannot replace: {}", path, errno_text());
        ::unlink(temporary.c_str());
        return Error{message};
    }
    return sync_directory(std::filesystem::path(path).parent_path().string());
}

}  // namespace armada
