"""Maps, routes and geodesy for drives: lat/lon <-> local metres (pyproj), route files, placed map images."""
