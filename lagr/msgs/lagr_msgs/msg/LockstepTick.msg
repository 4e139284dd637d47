# Lock-step handshake. The simulator announces tick `tick` on the clock key;
# each participant answers on its own done key once it has finished with it.
std_msgs/Header header
string host
uint64 tick
