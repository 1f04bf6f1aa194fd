# Nav2 Jazzy's nav2_msgs/msg/Costmap: a 2-D grid of costs (0 free .. 254 lethal, 255 unknown).

std_msgs/Header header
CostmapMetaData metadata
# Costs, row-major from cell (0, 0)
uint8[] data
