# museum visitors: walk to one of `exhibits` fixed points, dwell there, walk to another
motion: waypoints
speed: 0.1
exhibits: 6
dwell: 20.0
