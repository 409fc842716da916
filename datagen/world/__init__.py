"""The world: scenes (seed -> SceneSpec -> MJCF), the navmap, the action model and the simulator.

Nothing here knows about tasks, experts or storage.
"""
