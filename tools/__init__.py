"""Developer tools that are not part of the navviz package (run as ``python -m tools.NAME``)."""
