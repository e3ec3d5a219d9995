"""Run the profile case (as `fluidrl bench bench.cases=[profile]`) and dump its JSON."""
import json, sys
from fluidrl.app import compose_scene
from fluidrl.bench.config import BenchConfig
from fluidrl.bench.profile_bench import case_profile
from fluidrl.solver import SolverConfig
from fluidrl.solver.spec import BodySpec
bench = BenchConfig(windows=5, window_steps=50,
                    ball=BodySpec(shape="ball", radius=0.25, density_ratio=1.5, restitution=0.5, friction=0.2, rest_speed=0.25),
                    cross=BodySpec(shape="cross", arm_length=0.4, arm_width=0.16, density_ratio=1.5, restitution=0.5,
                                   friction=0.2, rest_speed=0.25))
res = case_profile(bench, SolverConfig(), compose_scene("music"))
json.dump(res, open(sys.argv[1], "w"), indent=1)
