# Lock-step handshake. The simulator announces tick `tick` on the clock key;
# each participant answers on its own done key once it has finished with it,
# with `next`: the earliest sim time (ns) it needs a tick again (its next rate
# loop wake-up, or the end of a budget it is working in). The simulator does
# not wait for it before that time. 0 means "the next tick".
std_msgs/Header header
string host
uint64 tick
uint64 next
