# The process graph, in process-compose's own format (https://f1bonacc1.github.io/process-compose/).
# `visuomotor up` runs it with the built-in launcher; `process-compose -f compose/process-compose.yaml up`
# runs the same file where process-compose is installed. Every service is restarted when it
# dies (a brain reloads its newest stored models; the experimenter runs the cut step again).
# Every service is a client of the loopback router; set VM_ZENOH_CONFIG (see compose/zenoh/)
# to point a service at a router on another machine. A readiness probe takes about 0.6 s
# (`python benchmarks/cli_startup.py`), the router's about 1 s (one client's probe message must
# arrive at another through it, so nothing starts on a router that does not deliver), well
# inside the 5 s timeout; a service that is not ready after 120 probes (2 minutes: the brains
# load torch and wait for the sim) is stopped as failed.
version: "0.5"
environment:
  - PYTHONUNBUFFERED=1
processes:
  router:
    description: zenoh router on loopback (tcp/127.0.0.1:7447 unless VM_ZENOH_ENDPOINT says otherwise)
    command: python -m services.runtime.router
    readiness_probe:
      exec:
        command: python -m orchestrator.probe router
      initial_delay_seconds: 0
      period_seconds: 1
      timeout_seconds: 5
      failure_threshold: 120
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
  # --- the motion sketch (the motion-sketch paper): the mobile robot on world "sketch" ---------------------
  sim-sketch:
    description: pybullet sim of the sketch layout (mobile robot, target, static and moving obstacle)
    command: python -m sim --world sketch --layout sketch --seed "${VM_SIM_SEED:-0}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      router:
        condition: process_healthy
    readiness_probe:
      exec:
        command: python -m orchestrator.probe alive sim all --world sketch
      period_seconds: 1
      timeout_seconds: 5
      failure_threshold: 120
  # A turn's flow stays inside the ±24 px search, and a window counts as unmatched only when its
  # texture is nearly flat (at the default 2 grey levels per pixel the near floor's smooth noise
  # left half the windows unmatched in motion; docs/motion-sketch.md).
  vision-mobile:
    description: block-matching flow, colour blobs and the five-window tracker of the mobile robot
    command: python -m services.vision --world sketch --robot mobile --search-px 48 --min-contrast-per-px 0.5 --store-dir "${VM_SKETCH_STORE_DIR:-models}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      sim-sketch:
        condition: process_healthy
    readiness_probe:
      exec:
        command: python -m orchestrator.probe alive vision mobile --world sketch
      period_seconds: 1
      timeout_seconds: 5
      failure_threshold: 120
  learner-mobile:
    description: stage 1 of the motion sketch (flow basis by LMedS and SVD) for the mobile robot
    command: python -m services.learner --world sketch --robot mobile --store-dir "${VM_SKETCH_STORE_DIR:-models}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      sim-sketch:
        condition: process_healthy
    readiness_probe:
      exec:
        command: python -m orchestrator.probe alive learner mobile --world sketch
      period_seconds: 1
      timeout_seconds: 5
      failure_threshold: 120
  qlearner-mobile:
    description: stages 2-4 of the motion sketch (Q-learning pursuit, avoidance, coordination)
    command: python -m services.qlearner --world sketch --robot mobile --store-dir "${VM_SKETCH_STORE_DIR:-models}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      sim-sketch:
        condition: process_healthy
    readiness_probe:
      exec:
        command: python -m orchestrator.probe alive qlearner mobile --world sketch
      period_seconds: 1
      timeout_seconds: 5
      failure_threshold: 120
  # --- the approach (the pass paper §3.1): one humanoid and a post for the partner on world "pass" --
  # VM_APPROACH_SPEC: the robot's spec file, where it is not sim/robots/<VM_APPROACH_ROBOT>.toml.
  sim-approach:
    description: pybullet sim of one humanoid's layout (approach, or kick for the kick and the trap)
    command: python -m sim --world pass --layout "${VM_APPROACH_LAYOUT:-approach}" --robots "${VM_APPROACH_ROBOT:-hoap1}=${VM_APPROACH_SPEC:-}" --seed "${VM_SIM_SEED:-0}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      router:
        condition: process_healthy
    readiness_probe:
      exec:
        command: python -m orchestrator.probe alive sim all --world pass
      period_seconds: 1
      timeout_seconds: 5
      failure_threshold: 120
  vision-approach:
    description: colour blobs and block-matching flow of the approaching humanoid
    command: python -m services.vision --world pass --robot "${VM_APPROACH_ROBOT:-hoap1}" --store-dir "${VM_APPROACH_STORE_DIR:-runs/approach/models}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      sim-approach:
        condition: process_healthy
  learner-approach:
    description: babbling, forward/inverse nets, SOM and m_ij of the approaching humanoid
    command: python -m services.learner --world pass --robot "${VM_APPROACH_ROBOT:-hoap1}" --store-dir "${VM_APPROACH_STORE_DIR:-runs/approach/models}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      sim-approach:
        condition: process_healthy
  selector-approach:
    description: primitive selector, eqs. 8-12 of the pass paper, for the approaching humanoid
    command: python -m services.selector --world pass --robot "${VM_APPROACH_ROBOT:-hoap1}" --store-dir "${VM_APPROACH_STORE_DIR:-runs/approach/models}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      sim-approach:
        condition: process_healthy
  # --- the face-to-face pass (the pass paper §2): both humanoids on world "rally", one brain each ------
  # Written for the pair hoap1,hoap2 by orchestrator/rally/graph.py (`run pass --robots A,B` writes
  # its own pair's into its run folder): the sim, then each robot's brain from one template.
  sim-pass:
    description: pybullet sim of the pass layout (hoap1 and hoap2 face to face, the ball between)
    command: python -m sim --world rally --layout pass --robots hoap1=hoap1 --robots hoap2=hoap2 --in-order --seed "${VM_SIM_SEED:-0}" --overview-hz "${VM_PASS_OVERVIEW_HZ:-5}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      router:
        condition: process_healthy
    readiness_probe:
      exec:
        command: python -m orchestrator.probe alive sim all --world rally
      period_seconds: 1
      timeout_seconds: 5
      failure_threshold: 120
  vision-hoap1:
    description: colour blobs and flow of hoap1 in the pass
    command: python -m services.vision --world rally --robot hoap1 --store-dir "${VM_PASS_STORE_DIR:-runs/pass/models}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      sim-pass:
        condition: process_healthy
  learner-hoap1:
    description: announces its stored maps, kick net, trap predictor and flows of hoap1 in the pass
    command: python -m services.learner --world rally --robot hoap1 --store-dir "${VM_PASS_STORE_DIR:-runs/pass/models}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      sim-pass:
        condition: process_healthy
  selector-hoap1:
    description: approach, kick and trap modules of hoap1 in the pass
    command: python -m services.selector --world rally --robot hoap1 --store-dir "${VM_PASS_STORE_DIR:-runs/pass/models}" --follow-behavior
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      sim-pass:
        condition: process_healthy
  behavior-hoap1:
    description: the module state machine of hoap1 in the pass
    command: python -m services.behavior --world rally --robot hoap1 --store-dir "${VM_PASS_STORE_DIR:-runs/pass/models}" --partner hoap2 --first-kicker hoap1 --modules "${VM_PASS_MODULES:-learned}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      sim-pass:
        condition: process_healthy
  vision-hoap2:
    description: colour blobs and flow of hoap2 in the pass
    command: python -m services.vision --world rally --robot hoap2 --store-dir "${VM_PASS_STORE_DIR:-runs/pass/models}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      sim-pass:
        condition: process_healthy
  learner-hoap2:
    description: announces its stored maps, kick net, trap predictor and flows of hoap2 in the pass
    command: python -m services.learner --world rally --robot hoap2 --store-dir "${VM_PASS_STORE_DIR:-runs/pass/models}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      sim-pass:
        condition: process_healthy
  selector-hoap2:
    description: approach, kick and trap modules of hoap2 in the pass
    command: python -m services.selector --world rally --robot hoap2 --store-dir "${VM_PASS_STORE_DIR:-runs/pass/models}" --follow-behavior
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      sim-pass:
        condition: process_healthy
  behavior-hoap2:
    description: the module state machine of hoap2 in the pass
    command: python -m services.behavior --world rally --robot hoap2 --store-dir "${VM_PASS_STORE_DIR:-runs/pass/models}" --partner hoap1 --first-kicker hoap1 --modules "${VM_PASS_MODULES:-learned}"
    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
    depends_on:
      sim-pass:
        condition: process_healthy
