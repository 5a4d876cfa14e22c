#pragma once

// `armada operator`: the workstation console. A window (OpenCV highgui, Qt)
// with the fleet view and, during a session, the robot's cameras, the FLOAT
// curve and the reference of the rewind step; verdict and takeover keys; a
// teleoperation device streaming TeleopCommands at command_rate_hz.
// docs/operator.md has the key map.

#include <functional>
#include <memory>

#include "armada/common/result.hpp"
#include "armada/config/operator_config.hpp"

namespace armada::console {

class OperatorConsole {
public:
    static Result<std::unique_ptr<OperatorConsole>> start(const config::OperatorConfig& config);
    ~OperatorConsole();
    OperatorConsole(const OperatorConsole&) = delete;
    OperatorConsole& operator=(const OperatorConsole&) = delete;

    // Shows the window until the operator quits (q, Esc, closing it) or stop() holds.
    // Until stop(), the window closes, or another console with this id that
    // started first is found (duplicate_of() then names it).
    void run(const std::function<bool()>& stop);
    std::string duplicate_of() const;

    class Impl;

private:
    explicit OperatorConsole(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace armada::console
