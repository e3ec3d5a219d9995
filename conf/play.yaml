# fluidrl play: episodes of a scene under a controller; task metrics and frames per second on the
# terminal, a Rerun recording (and with play.video=true an MP4) in the run's directory.
# The top-level keys besides solver/reward/scene equal the fields of fluidrl.app.configs.PlayConfig:
# `fluidrl play scene=music controller=random episodes=20 video=true`.
defaults:
  - solver: default
  - reward: balance
  - scene: balance_smoke_ball   # a scene sets its reward (and solver=liquid for a liquid) itself
  - _self_
  - override hydra/output: fluidrl

controller: scripted   # random | scripted | idle | <run dir> (a trained policy) | <run dir>/policies/policy_<k>.pt
opponent: ""           # a ball game's right player: empty = the same as controller, else any controller value (head to head)
episodes: 4            # seeded episodes, stepped together in one batch
seed: 0                # episode k starts from seed + k
record: true           # Rerun recording of episode 0 (play.rrd)
record_every: 2        # log every k-th step
video: false           # also write play.mp4 of episode 0
video_fps: 25          # frames per second of the MP4 (a frame every 1 / (dt video_fps) steps)
realtime: false        # pace the steps at dt (an animation preview) instead of as fast as possible

hydra:
  job:
    name: play
