#pragma once

namespace armada::dds {

// Routes Fast DDS's own log (warnings and errors) into spdlog, so that it gets
// our timestamps and ids and stays off stdout (which carries --json output).
void install_fastdds_log_bridge();

}  // namespace armada::dds
