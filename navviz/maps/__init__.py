"""Public navigation maps and routes: OpenStreetMap -> plan-view map + road graph, route files.

Beside ``sim/`` and ``io/``: these modules complete a session with a map and a route.
"""
