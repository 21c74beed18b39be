"""Maps, routes and geodesy for drives: lat/lon <-> local metres (pyproj), route files, placed map
images, OpenStreetMap -> plan-view map + road graph.

Beside ``sim/`` and ``io/``: these modules complete a session with a map and a route.
"""
