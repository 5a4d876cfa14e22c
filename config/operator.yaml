# armada operator: the operator workstation app (or the simulated operator).
operator_id: operator_1         # required
tasks: [pick_place, push]       # tasks this operator serves; empty or absent: every task
device: simulated               # simulated | keyboard | spacemouse | force_dimension
command_rate_hz: 50.0
scaling: 1.0
hold_time_s: 2.0                # simulated operator: time spent per intervention
verdict: success                # simulated operator: success | failure | false_alarm | discarded
dds:
  domain_id: 0
  profile: loopback
log:
  level: info
