# armada float serve: the FLOAT failure-detection service.
# Every key is optional unless marked; docs/configuration.md has the schema.
service_id: float
workers: 2                      # evaluation threads (episodes of different robots run in parallel)
dds:
  domain_id: 0
  profile: loopback-udp         # loopback | loopback-udp (restarts after a crash, see loopback.xml) | lan | discovery-client | /path/to/profile.xml
log:
  level: info
detectors:                      # side by side on every episode, each with its own calibration
  - name: float
    kind: float
    epsilon: 0.1                # entropic regularisation on the 1 - cos cost
    max_iterations: 1000
    tolerance: 1.0e-9           # reference precision: POT's stop rule (L2 marginal error)
    fast_tolerance: 1.0e-4      # fast precision: L1 marginal error; keeps lambda within ~1e-5
    budget_ms: 0                # per evaluation; 0: no budget (a late result is still delivered)
    expert_selection: min       # min (paper) | balanced_argmin (authors' release)
    precision: fast             # fast | reference
    stride: 1                   # evaluate every stride-th step (the release: action chunk Ta)
    rewind_ratio: 0.2           # epsilon_r: rewind to the latest t with lambda(t) <= 0.2 lambda(t0)
alert_when: any                 # any (OR of every detector) | a detector's name (the rest are shadows)
calibration:
  delta_initial: 10.0           # percent; threshold = (100 - delta)-th percentile
  delta_step: 2.5
  state_file: float-calibration.yaml
  frozen: false                 # true: verdicts change nothing (evaluate at a fixed threshold)
  false_alarm_margin: 0.1       # after a false alarm, the episode alerts again only 10 % above that alert's index, after its step
replay_age_ms: 500              # older on arrival: replayed history, every step evaluated
robots: []                      # robots served; empty: any
max_robots: 128
reviewers: [reviewer]           # may judge any episode; an operator only its own sessions
library_root: ""                # unlisted (task, version) -> <library_root>/<task>/<version>/
libraries:
  - task: pick_place
    policy_version: v1
    path: experts/pick_place/v1   # folder of .npy demonstrations (steps x d)
