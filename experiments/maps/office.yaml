# An office drawn by experiments/make_occupancy_map.py (a ROS map_server map).
image: office.pgm
resolution: 0.4
origin: [-20.0, -20.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
