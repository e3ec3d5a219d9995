# @package _global_
# The smoke variant trains as the water game does (conf/recipe/ballgame_winwin.yaml).
defaults:
  - ballgame_winwin
  - _self_
