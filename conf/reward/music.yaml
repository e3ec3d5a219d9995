# Eq. 8 of the paper (the music ball player), read as an event reward (music_terms' docstring):
# weights of paper Table 4. Keys equal the fields of fluidrl.scenes.rewards.MusicReward.
defaults:
  - /music_reward_schema@_here_
  - _self_

kind: music
w_fall: -10.0      # a fall to the floor, a note missed, or the right pad outside its window
w_err: -1.0        # a wrong pad
w_hit: 3.0         # the right pad within [t* - t_ac, t* + t_ac] ...
w_t: 1.0           # ... less w_t |t - t*|
