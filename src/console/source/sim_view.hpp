#pragma once

#include "armada/console/module.hpp"

namespace armada::console {

Result<void> run_sim_view(const sim::EpisodeRecord& record, const SimViewOptions& options, StopFunction stop);

}  // namespace armada::console
