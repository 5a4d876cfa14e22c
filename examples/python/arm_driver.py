#!/usr/bin/env python3
"""An arm driver for a robot node with `backend: external` (docs/connect-your-robot.md).

A real driver wraps its vendor's SDK in the same loop: publish the arm's state
and both camera frames at the arm's rate, move towards each ArmCommand, and
hold still when commands stop coming. This one drives a simulated point arm:
it moves towards the commanded position at no more than --max-speed and draws
what two cameras would see (the goal and the end effector) with numpy.

    python3 arm_driver.py --robot-id robot_1 --domain-id 0
"""

import argparse
import signal
import sys
import time

import numpy as np

import armada


def render(position, gripper, goal, size):
    """A side view (x right, z up) and a top-down wrist view around the end effector, BGR."""
    side = np.full((size, size, 3), 60, np.uint8)
    wrist = np.full((size, size, 3), 90, np.uint8)

    def to_pixel(u, v, u_range, v_range):
        col = int((u - u_range[0]) / (u_range[1] - u_range[0]) * (size - 1))
        row = int((1.0 - (v - v_range[0]) / (v_range[1] - v_range[0])) * (size - 1))
        return min(max(row, 0), size - 1), min(max(col, 0), size - 1)

    def disc(image, centre, radius, colour):
        rows, cols = np.ogrid[:size, :size]
        image[(rows - centre[0]) ** 2 + (cols - centre[1]) ** 2 <= radius**2] = colour

    disc(side, to_pixel(goal[0], goal[2], (-0.5, 0.5), (0.0, 0.6)), 4, (40, 200, 40))
    disc(side, to_pixel(position[0], position[2], (-0.5, 0.5), (0.0, 0.6)), 3,
         (200, 60, 40) if gripper >= 0.5 else (40, 60, 220))
    offset = np.asarray(goal[:2]) - np.asarray(position[:2])
    disc(wrist, to_pixel(offset[0], offset[1], (-0.3, 0.3), (-0.3, 0.3)), 5, (40, 200, 40))
    return side, wrist


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot-id", required=True)
    parser.add_argument("--domain-id", type=int, default=0)
    parser.add_argument("--profile", default="loopback", help="armada DDS profile (loopback, lan, or an XML file)")
    parser.add_argument("--rate-hz", type=float, default=50.0, help="arm_state rate")
    parser.add_argument("--frames-hz", type=float, default=20.0, help="camera_frames rate")
    parser.add_argument("--max-speed", type=float, default=0.25, help="the arm's speed limit, m/s")
    parser.add_argument("--hold-after-s", type=float, default=0.3,
                        help="no command for this long: hold still (the node is gone or stopped)")
    parser.add_argument("--start", type=float, nargs=3, default=[0.0, 0.0, 0.3], metavar=("X", "Y", "Z"))
    parser.add_argument("--goal", type=float, nargs=3, default=[0.2, 0.1, 0.1], metavar=("X", "Y", "Z"),
                        help="where the cameras draw the goal")
    parser.add_argument("--image-size", type=int, default=96)
    parser.add_argument("--fault-after-s", type=float, default=0.0,
                        help="report a fault (a protective stop) this long after starting; 0: never")
    args = parser.parse_args()

    stopping = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append(True))
    signal.signal(signal.SIGINT, lambda *_: stopping.append(True))

    participant = armada.Participant(args.domain_id, args.profile, "arm driver " + args.robot_id, args.robot_id)
    link = armada.DriverLink(participant, args.robot_id)
    position = np.array(args.start, dtype=float)
    target = position.copy()
    gripper = 0.0
    last_command = None
    holding = True
    started = time.monotonic()
    next_frames = started
    period = 1.0 / args.rate_hz
    print(f"arm driver {args.robot_id}: up at {position.tolist()}", file=sys.stderr, flush=True)
    while not stopping:
        tick = time.monotonic()
        command = link.wait_command(timeout_s=period)
        now = time.monotonic()
        if command is not None:
            target = np.array(command["position"], dtype=float)
            gripper = float(command["gripper"])
            last_command = now
        silent = last_command is None or now - last_command > args.hold_after_s
        if silent != holding:
            holding = silent
            print(f"arm driver {args.robot_id}: {'holding still' if holding else 'moving'}", file=sys.stderr,
                  flush=True)
        if holding:
            target = position.copy()
        step = target - position
        reach = args.max_speed * max(now - tick, period)
        distance = float(np.linalg.norm(step))
        position = position + (step if distance <= reach else step * (reach / distance))

        fault = ""
        if args.fault_after_s > 0 and now - started > args.fault_after_s:
            fault = "protective stop (simulated)"
        link.publish_state(position.tolist(), gripper=gripper, fault=fault)
        if now >= next_frames:
            side, wrist = render(position, gripper, args.goal, args.image_size)
            link.publish_frames(side, wrist)
            next_frames = now + 1.0 / args.frames_hz
    print(f"arm driver {args.robot_id}: stopped at {position.round(4).tolist()}", file=sys.stderr, flush=True)


if __name__ == "__main__":
    main()
