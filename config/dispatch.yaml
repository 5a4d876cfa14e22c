# armada dispatch: assigns intervention requests to idle operators.
dispatcher_id: dispatch
policy: fifo                    # fifo (paper) | margin | ageing | fleet_dagger
ageing_per_s: 0.01              # ageing: priority gained per second of waiting
ack_timeout_s: 5.0              # an unacknowledged assignment is revoked and re-queued
ownership_strength: 10          # the hot standby runs with a lower value
dds:
  domain_id: 0
  profile: loopback
log:
  level: info
