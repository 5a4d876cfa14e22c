# armada dispatch: assigns intervention requests to idle operators.
dispatcher_id: dispatch
policy: fifo                    # fifo (paper) | margin | ageing | fleet_dagger
ageing_per_s: 0.01              # ageing: priority gained per second of waiting
ack_timeout_s: 5.0              # an unacknowledged assignment is revoked and re-queued
ownership_strength: 10          # the hot standby runs with a lower value
standby_for: ""                 # a hot standby: the id of the dispatcher it stands in for
takeover_after_s: 2.5           # standby: takes over when the primary's heartbeat is this old
recovery_window_s: 1.0          # after a start: collect the durable topics before deciding
republish_period_s: 1.0         # live assignments are republished (the topic's deadline is 3 s)
robots: []                      # robots served; empty: any
tasks: []                       # tasks served; empty: any
dds:
  domain_id: 0
  profile: loopback-udp          # no SHM: restarts after a crash (config/loopback.xml says why)
log:
  level: info
