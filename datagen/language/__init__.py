"""Language: referring expressions, route descriptions, (later) augmentation and validators.

Text is generated from the scene and the trajectory, never from a fixed sentence, and every
generator returns the ids of the objects it mentions so tests can check them.
"""
