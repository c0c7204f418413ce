# The process graph, in process-compose's own format (https://f1bonacc1.github.io/process-compose/).
# `visuomotor up` runs it with the built-in launcher; `process-compose -f compose/process-compose.yaml up`
# runs the same file where process-compose is installed. Every service is a client of the loopback
# router; set VM_ZENOH_CONFIG (see compose/zenoh/) to point a service at a router on another machine.
version: "0.5"
environment:
  - PYTHONUNBUFFERED=1
processes:
  router:
    description: zenoh router on loopback (tcp/127.0.0.1:7447 unless VM_ZENOH_ENDPOINT says otherwise)
    command: visuomotor router
    readiness_probe:
      exec:
        command: visuomotor probe router
      initial_delay_seconds: 0
      period_seconds: 1
      timeout_seconds: 5
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 3
