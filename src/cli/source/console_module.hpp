#pragma once

#include "armada/console/module.hpp"

namespace armada::cli {

// The window apps' module (armada/console/module.hpp), loaded once.
Result<const console::ModuleEntry*> load_console_module();

// Whether a window can open here: an Error naming the missing display.
Result<void> require_display(const char* instead);

}  // namespace armada::cli
