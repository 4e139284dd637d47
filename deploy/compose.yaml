# The robot as containers: one service per LAGR computer, plus the simulator
# standing in for the vehicle and the Zenoh router. Every host connects to the
# router by its service name; multicast scouting is off in every config.
#
#   docker build -t lagr .            # from the repository root
#   docker compose -f deploy/compose.yaml up
#
# On the real robot, drop the sim service, give lowlevel the CAN card
# (network_mode: host and --can-interface socketcan --can-channel can0) and
# the eyes their cameras (devices: /dev/video0, --source video).
# For the systemd units' real-time settings, add --rt-priority 50 --cpu-latency-us 0
# to lowlevel's command with cap_add: [SYS_NICE] and devices: [/dev/cpu_dma_latency].
name: lagr
x-host: &host
  image: lagr
  build: {context: .., dockerfile: Dockerfile}
  depends_on: [router]
  restart: on-failure
  environment:
    LAGR_NS: lagr

services:
  router:
    image: lagr
    build: {context: .., dockerfile: Dockerfile}
    command: ["lagr", "router", "--zenoh-config", "/app/deploy/zenoh/router.json5", "--listen", "tcp/0.0.0.0:7447"]
    ports: ["7447:7447"]
    restart: on-failure

  sim:
    <<: *host
    command: ["python", "-m", "sim_bridge", "--zenoh-config", "/app/deploy/zenoh/sim.json5",
              "--connect", "tcp/router:7447", "--world", "cul_de_sac", "--lockstep",
              "--expect", "lowlevel", "--expect", "eye/left", "--expect", "eye/right", "--expect", "planner"]

  lowlevel:
    <<: *host
    command: ["python", "-m", "lowlevel", "--zenoh-config", "/app/deploy/zenoh/lowlevel.json5",
              "--connect", "tcp/router:7447", "--clock", "sim", "--lockstep",
              "--datum", "33.7756,-84.3963", "--initial-pose", "0,0,0"]

  eye-left:
    <<: *host
    command: ["python", "-m", "eye", "--zenoh-config", "/app/deploy/zenoh/eye.json5",
              "--connect", "tcp/router:7447", "--pair", "left", "--clock", "sim", "--lockstep"]

  eye-right:
    <<: *host
    command: ["python", "-m", "eye", "--zenoh-config", "/app/deploy/zenoh/eye.json5",
              "--connect", "tcp/router:7447", "--pair", "right", "--clock", "sim", "--lockstep"]

  planner:
    <<: *host
    command: ["python", "-m", "planner_host", "--zenoh-config", "/app/deploy/zenoh/planner.json5",
              "--connect", "tcp/router:7447", "--clock", "sim", "--lockstep", "--goal", "16,0",
              "--control", "feedback", "--map-size", "54", "--map-file", "/var/lib/lagr/map.npz"]
    volumes: ["planner-map:/var/lib/lagr"]

volumes:
  planner-map: {}
