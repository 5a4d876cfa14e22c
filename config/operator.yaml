# armada operator: the operator workstation app (or the simulated operator).
operator_id: operator_1         # required
tasks: [pick_place, push]       # tasks this operator serves; empty or absent: every task
device: simulated               # simulated | keyboard | spacemouse | force_dimension
command_rate_hz: 50.0
scaling: 1.0
simulated_behaviour: teleop     # simulated operator: teleop (steers the arm to finish the task) | hold (holds, then releases)
hand_back_after_steps: 0        # teleop: hand back to the policy after this many steps; 0: finish the task itself
teleop_timeout_s: 60            # teleop: give up with verdict failure after this long
hold_time_s: 2.0                # hold: time spent per intervention
verdict: success                # hold: success | failure | false_alarm | discarded
dds:
  domain_id: 0
  profile: loopback
log:
  level: info
