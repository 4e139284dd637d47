# One CAN FD frame (up to 64 data bytes), on <ns>/can/<channel> beside the classic CanFrame samples,
# for a base that speaks CAN FD. dlc is the data's length in bytes (0-8, 12, 16, 20, 24, 32, 48, 64).
std_msgs/Header header
uint32 id
bool is_extended
bool is_error
bool bitrate_switch
bool error_state_indicator
uint8 dlc
uint8[] data
