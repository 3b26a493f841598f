# naomi — default configuration: simulated NAO, synthetic child, text speech, English.
# Every key is validated at start-up; a wrong key or value names the file and the key.
robot_id: nao            # namespaces every key: <prefix>/<robot_id>/...
prefix: naomi
lang: en                 # the robot's language (its lines): en | pt
languages: [en, pt]      # grammars accepted for commands
log_level: INFO

# Handed to zenoh.Config unchanged (mode, endpoints, TLS, authentication).
# CLI commands and stand-alone adapters connect to these listen endpoints.
zenoh:
  mode: peer
  listen:
    endpoints: ["tcp/127.0.0.1:7447"]
  scouting:
    multicast:
      enabled: false

skeleton:
  adapter: synthetic     # synthetic | replay | camera (webcam, video file: see README) | none
  height_m: 1.2          # a child of about 7
speech_in:
  adapter: console       # console | pocketsphinx | none (utterances on the bus always work)
speech_out:
  adapter: log           # log | espeak | robot | none
robot:
  adapter: sim           # sim | naoqi | none
  gui: false

store:
  path: var/naomi.db     # relative to this file

fsm:
  record_seconds: 5      # the query window recorded after "do you know this movement?"
  demos_to_learn: 3
  require_calibration: false
  user_lost_seconds: 3
  query_window_as_demo: false
  time_scale: 1.0        # tests run the waits faster (0.1 = ten times faster)
  timeouts:
    listen: 30
    record_demo: 20
    kinesthetic: 60
    classify: 10
    learn: 30
    reproduce: 60
    name: 8

imitation:
  mirror: true           # face to face: the robot is the user's mirror image
  speed: 0.3
  # cpu_latency_us: 0    # hold a Linux PM QoS request while running (needs root or write
  #                      # access to /dev/cpu_dma_latency): idle CPUs poll instead of
  #                      # sleeping, the mirroring path's own latency drops ~2x; costs power

recognition:
  method: dbmm           # dbmm | svm | nb
  moving_pose: true      # DBMM's third member (per-frame nearest neighbours; +0.9 ms per window)
  mp_codebook: 32        # its frames kept per movement as k-means centres (0: all, ~90 ms per window)

library:
  builtin: true          # build the default movements on first start
