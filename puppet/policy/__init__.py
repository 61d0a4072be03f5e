"""Policy files: ONNX loading with onnxruntime, metadata schema and validation, the library.

    library = PolicyLibrary.load("policies")     # refuses mismatching files, with reasons
    policy = library.get("stand")                 # or "walk", "episodic:<name>"
    action = policy.act(obs)                       # (J,), raises NonFiniteAction
"""

from puppet.policy.library import PolicyLibrary
from puppet.policy.metadata import PolicyFileError, PolicyMetadata, WalkTiming
from puppet.policy.policy import NonFiniteAction, NonFiniteObservation, Policy

__all__ = ["Policy", "PolicyLibrary", "PolicyMetadata", "PolicyFileError", "WalkTiming",
           "NonFiniteAction", "NonFiniteObservation"]
