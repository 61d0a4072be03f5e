"""Reference motion generators: the kinematic targets x_t the policies imitate.

``standing.StandingReference`` (f_perp), ``walking.WalkingReference`` (f_peri) and
``episodic.EpisodicMotion`` (f_epis) all return a ``state.RefState`` batch in world
coordinates, mapped from path-frame-relative motion. ``tables`` holds the dense
sampling and interpolation shared by the tabulated generators. See
docs/reference_motions.md.
"""

from sim.reference.state import RefState

__all__ = ["RefState"]
