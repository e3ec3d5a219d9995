"""The scripted baselines as controllers: each scene's ``scripted_action`` (privileged state: it
reads the body and the jets directly), the reference a learned controller is measured against."""

from __future__ import annotations

from fluidrl.scenes.base import Scene


def scripted_controller(scene: Scene):
    """A controller ``(obs, scene, agent) -> (B, 3)`` playing the scene's scripted baseline."""

    def act(obs: dict, sc: Scene, agent: int):
        return sc.scripted_action(agent)

    return act
