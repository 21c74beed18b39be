"""navviz: goal-directed navigation cost maps learned without precise localization.

The package follows the data flow of DESIGN.md, one sub-package per stage:
sim/ -> session/ -> route/ -> labels/ -> model/ -> costmap/ -> evaluate/, with ui/ (viser)
and log/ (rerun) reading all of them. A stage imports only the stages above it.
"""

__version__ = "0.1.0"
