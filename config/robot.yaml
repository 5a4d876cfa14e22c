# armada robot: the robot node (one per robot PC, or per simulated robot).
robot_id: robot_1               # required
task: pick_place                # required
policy_version: v1
backend: sim
control_rate_hz: 10.0
max_steps: 300                  # episode length cap L (<= policy_embedding history depth 1000)
embedding_dim: 64
rewind:
  max_speed_mps: 0.25
teleop:
  max_speed_mps: 0.5
  command_deadline_ms: 200      # hold still when no teleop command arrives for this long
  workspace:
    min: {x: -0.5, y: -0.5, z: 0.0}
    max: {x: 0.5, y: 0.5, z: 0.6}
camera:
  width: 96
  height: 96
  jpeg_quality: 90
dds:
  domain_id: 0
  profile: loopback
log:
  level: info
