# Nav2 Jazzy's nav2_msgs/msg/CostmapMetaData: what a Costmap's data describes.

# When the static map was loaded
builtin_interfaces/Time map_load_time
# When the costmap was last updated
builtin_interfaces/Time update_time
# Name of the layer (empty: the master costmap)
string layer
# Cell size [m/cell]
float32 resolution
# Cells along x
uint32 size_x
# Cells along y
uint32 size_y
# Pose of the corner of cell (0, 0) in the world [m, m, rad]
geometry_msgs/Pose origin
