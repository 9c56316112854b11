"""The number checks every driver applies to its public parameters before any byte is sent.

They are pure, so they live in `graspio.protocols.checks` (where the codecs use them too); this
module re-exports all of them (its ``__all__``) under the drivers' name. The rules are in that
module's docstring.
"""

from __future__ import annotations

from graspio.protocols.checks import *  # noqa: F403  (the re-export is the point)
from graspio.protocols.checks import __all__  # noqa: F401  (the same names, for callers)
