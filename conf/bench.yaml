# fluidrl bench: the solver's run time against its error on the validation cases.
# Writes a table to the terminal and bench.json, a PNG plot and a Rerun recording into the run's
# output directory. Keys of `bench` equal the fields of fluidrl.bench.config.BenchConfig.
defaults:
  - bench_schema@bench    # BenchConfig, registered by fluidrl.app: refuses unknown bench.* keys
  - solver: default
  - body@bench.ball: ball   # conf/body/ball.yaml: the coupled case's ball
  - body@bench.cross: cross # conf/body/cross.yaml: the coupled case's cross
  - _self_
  - override hydra/output: fluidrl   # conf/hydra/output/fluidrl.yaml: run dirs under outputs/

bench:
  mode: quick             # quick (< 2 min) | full (< 30 min, the refinement study)
  cases:                  # run in this order
    - taylor_green
    - cavity_re100
    - cavity_re400
    - smoke_jet
    - smoke_body          # two-way coupled ball and cross: trajectory error, env-steps/s, adaptive-grid estimate
    - viscosity           # the viscous term's run time against error on the smoke balance scene (ball trajectory, jet profile)
    - liquid              # dam break run time against error per level-set scheme, liquid+ball/cross env-steps/s, volume books
    - jet_delivery        # each jet model's centreline speed and momentum flux against the configured speed (smoke, liquid)
    - profile             # ms a step by stage (advection, jets, body, level set, solve by multigrid level, ...) on each scene type
    - scenes              # env-steps/s of each scene's vector env; full mode: random vs scripted over scene_episodes seeded episodes
    - train               # one training iteration's wall time by phase (simulation, policy, autoencoder, TRPO, logging) per network
                          # (also by name: shallow_water, docs/shallow_water.md; learn, the training recipe over seeds)
  warmup_steps: 20        # steps before timing starts (numba compilation happens here)
  windows: 5              # timing windows per measurement; the median is reported
  window_steps: 50        # solver steps per timing window
  batch: 8                # simulations stepped together in the batched timing
  scenes:                 # conf/scene/ names of the scenes case
    - balance_smoke_ball
    - balance_smoke_cross
    - balance_liquid_ball
    - balance_liquid_cross
    - ballgame_winwin          # water (Section 5.2)
    - ballgame_zerosum
    - ballgame_winwin_smoke    # the smoke variants (not in the paper)
    - ballgame_zerosum_smoke
    - music
  train_scene: balance_smoke_ball   # the train case's recipe: conf/train.yaml with scene=<this>
  train_policies: [default, paper]  # conf/policy/ networks the train case times
  train_iterations: 2     # iterations per network; the last is reported
  train_subsample:        # per network, the fraction of the recipe's horizon and Adam steps it is timed on (then extrapolated)
    paper: 0.1            # Fig. 6's network: ~50 s an iteration at full size on 2 cores
  scene_episodes: 20      # seeded episodes per controller in the scenes case's evaluation (full mode)
  learn_scene: balance_smoke_ball   # the learn case's recipe: fluidrl train scene=<this> seed=<k> <learn_overrides>
  learn_seeds: [0, 1, 2]  # trained in sequence
  learn_overrides: []     # the recipe's budget or changes, e.g. [algo.iterations=40]
  record: true            # write a Rerun recording of the smoke jet scene
  plot: true              # write the run time against error PNG

hydra:
  job:
    name: bench
