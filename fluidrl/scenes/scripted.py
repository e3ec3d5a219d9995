"""The scripted baselines as controllers: each scene's ``scripted_action`` (privileged state: it
reads the body and the jets directly), the reference a learned controller is measured against."""

from __future__ import annotations

from fluidrl.scenes.protocol import SceneBase


def scripted_controller(scene: SceneBase):
    """A controller ``(obs, scene, agent) -> (B, A)`` playing the scene's scripted baseline."""

    def act(obs: dict, sc: SceneBase, agent: int):
        return sc.scripted_action(agent)

    return act
