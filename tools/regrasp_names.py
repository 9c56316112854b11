"""The names of paper 003's objects and configurations (003_13855e38aa0055aa.txt Table II), for
the command line to check before anything heavy is imported.

`graspio.tools.regrasp_trials` holds the objects and configurations themselves and imports the
world (pybullet); tests/tools/test_refusals.py checks that these names are exactly its names.
"""

from __future__ import annotations

OBJECTS = ("o0", "o1", "o2", "o3", "o4", "o5", "o6", "o7", "o8", "o9")
CONFIG_NAMES = (
    "z 10 %",
    "z 20 %",
    "z 30 %",
    "y 10 %",
    "y 20 %",
    "y 30 %",
    "yz 10 %",
    "yz 20 %",
    "yz 30 %",
    "β 10°",
    "β 20°",
    "β 30°",
    "y β 10",
    "y β 20",
    "y β 30",
)
