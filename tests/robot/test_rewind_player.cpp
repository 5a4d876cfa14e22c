// The rewind's speed profile: within the speed limit, and never changing by
// more than the acceleration limit allows from one period to the next —
// braking into t* included, whatever the path's length.

#include <catch2/catch.hpp>

#include <cmath>

#include "armada/robot/rewind_player.hpp"

namespace robot = armada::robot;
using robot::Vec3;

TEST_CASE("a rewind accelerates, cruises and brakes to t* within its limits, for paths of any length") {
    constexpr double max_speed = 0.25, accel = 1.0, dt = 0.1;
    for (const double length : {0.004, 0.013, 0.0225, 0.05, 0.137, 0.3, 0.5049}) {
        INFO("path of " << length << " m");
        // A recorded path: poses 1 cm apart, the last one possibly nearer.
        std::vector<Vec3> path;
        std::vector<double> grippers;
        for (double s = 0.01; s < length + 1e-12; s += 0.01) {
            path.emplace_back(s, 0.0, 0.0);
            grippers.push_back(0.0);
        }
        if (path.empty() || path.back().x() < length - 1e-12) {
            path.emplace_back(length, 0.0, 0.0);
            grippers.push_back(0.0);
        }
        robot::RewindPlayer player(max_speed, accel);
        player.start(path, grippers, Vec3::Zero());
        double position = 0.0, speed = 0.0;
        int periods = 0;
        while (!player.path_done() && periods < 1000) {
            const double next = player.next(dt, 0.0).position.x();
            const double new_speed = (next - position) / dt;
            CHECK(new_speed <= max_speed + 1e-12);
            CHECK(std::abs(new_speed - speed) <= accel * dt + 1e-12);
            position = next;
            speed = new_speed;
            ++periods;
        }
        CHECK(player.path_done());
        CHECK(position == Approx(length).margin(1e-12));
        CHECK(speed <= accel * dt + 1e-12);  // it stops from a crawl, not from speed
    }
}

TEST_CASE("a rewind over steps where the arm stood still finishes in one period") {
    robot::RewindPlayer player(0.25, 1.0);
    const Vec3 here(0.1, 0.2, 0.3);
    player.start({here, here, here}, {0.0, 1.0, 1.0}, here);
    const auto command = player.next(0.1, 0.0);
    CHECK(player.path_done());
    CHECK(command.position == here);
    CHECK(command.gripper == 1.0);
}
