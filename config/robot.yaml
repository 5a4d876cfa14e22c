# armada robot: the robot node (one per robot PC, or per simulated robot).
robot_id: robot_1               # required
task: pick_place                # required
policy_version: v1
backend: sim                    # sim; external: an arm driver process; plugin: a RobotBackend library (docs/connect-your-robot.md)
embeddings: node                # node: the node's policy publishes them; external: a separate policy process does
policy:
  kind: nearest_neighbour       # (sim only) or torchscript: the learned policy of file; external: a policy process
  # file: /var/lib/armada/policies/pick_place.pt   # from `armada policy train`; required for torchscript
  action_samples: 16            # chunks of 8 actions sampled every 2 steps for STAC; 0: none
  deadline_ms: 100              # external: no action this long after an observation: the arm holds
external:                       # backend external: the arm driver
  timeout_ms: 200               #   no arm_state this long: the driver is silent, the arm holds
  camera_timeout_ms: 500
# plugin:                       # backend plugin
#   path: /usr/lib/x86_64-linux-gnu/armada/libmy_arm.so
#   config: {port: /dev/ttyUSB0}  # handed to the plugin as YAML text
control_rate_hz: 10.0
max_steps: 160                  # episode length cap L (<= 1000, the policy_embedding history)
episodes: 0                     # 0: run episodes until stopped
pause_between_episodes_s: 0.5
data_dir: /var/lib/armada/episodes   # the episode store; "" for none
start:                          # before the first episode, wait (at most timeout_s) until
  wait_for_observers: 0         #   this many readers subscribe to the observations (recorder, consoles)
  wait_for_detector: false      #   a FLOAT service subscribes to the embeddings
  timeout_s: 10
rewind:
  max_speed_mps: 0.25
  max_accel_mps2: 1.0
teleop:
  max_speed_mps: 0.5
  command_deadline_ms: 200      # hold still when no teleop command arrives for this long
  reassign_after_s: 10          # held that long without commands (the operator is silent): ask for another operator
  workspace:
    min: {x: -0.5, y: -0.5, z: 0.0}
    max: {x: 0.5, y: 0.5, z: 0.6}
camera:
  width: 96
  height: 96
  jpeg_quality: 90
sim:
  engine: mujoco                # or planar: the rule-based world, ~100x cheaper (docs/sim.md)
  demos: /var/lib/armada/demos/pick_place   # from `armada sim demos`: nearest_neighbour's demonstrations
  seed: 1                       # episode n runs the scene of seed + n
  embedding_dim: 64             # the encoder of the demonstrations (armada sim demos --embedding-dim)
  failures:
    slip_rate: 0.1
    knock_over_rate: 0.05
    stall_rate: 0.05
    wrong_target_rate: 0.05
    lighting_change_rate: 0.05
    distractors: 1
    force: none
dds:
  domain_id: 0
  profile: loopback
log:
  level: info
