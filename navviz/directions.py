"""The three directions every stage speaks of, defined once: a fake instruction, the turn
a path takes at a junction, the planner's goal (a leaf module any layer may import)."""

from __future__ import annotations

from typing import Literal

Direction = Literal["straight", "left", "right"]
DIRECTIONS: tuple[Direction, ...] = ("straight", "left", "right")
