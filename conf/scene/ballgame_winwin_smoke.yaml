# @package _global_
# The cooperative ball game in smoke: not in the paper (Section 5.2 plays it with water jets,
# scene=ballgame_winwin). Everything else is conf/scene/ballgame_winwin.yaml's.
defaults:
  - ballgame_winwin
  - override /solver: default
  - _self_

scene:
  name: ballgame_winwin_smoke
  fluid: smoke
  jet_defaults:               # both jets; their tracks and the rest are conf/scene/ballgame_winwin.yaml's
    model: force              # the wind template of Fig. 4 (the water game's spouts are inflow)
    speed: 11.0               # m/s; not in the paper: the slowest smoke jet that holds the ball near 1.5 m (the balance scenes); 16-20 m/s lift it above the board but still do not lob it over
