# @package _global_
# The smoke variant trains as the water game does (conf/recipe/ballgame_zerosum.yaml).
defaults:
  - ballgame_zerosum
  - _self_
