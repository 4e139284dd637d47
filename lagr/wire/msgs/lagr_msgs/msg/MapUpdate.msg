# Cells of the combined planning cost that changed, in grid indices.
# cost: 0 free .. 254 lethal, 255 unknown.
std_msgs/Header header
float32 resolution
float64 origin_x
float64 origin_y
int32[] ix
int32[] iy
uint8[] cost
