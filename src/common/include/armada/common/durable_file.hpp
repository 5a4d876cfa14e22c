#pragma once

// Writes that survive a crash or a power cut: what armada keeps (calibration,
// episode stores, recordings) is fsynced, and so is the folder that names it,
// so after a reboot a file is either the old one or the new one, never empty.

#include <cstddef>
#include <string>
#include <string_view>

#include "armada/common/result.hpp"

namespace armada {

// All of `size` bytes written, retrying short and interrupted writes: 0, or
// the errno that stopped it (the caller names the file).
int write_fully(int fd, const void* data, std::size_t size);
// The file's data and size to the disk; path only names it in the error.
Result<void> sync_file(int fd, const std::string& path);
// A folder's entries (a created, renamed or removed file) to the disk.
Result<void> sync_directory(const std::string& directory);
// path replaced by bytes: written to path + ".tmp", synced, renamed over path,
// the folder synced. When writing fails the temporary is removed and path is
// untouched; when only the folder's sync fails, path is already replaced.
Result<void> write_file_durably(const std::string& path, std::string_view bytes);

}  // namespace armada
