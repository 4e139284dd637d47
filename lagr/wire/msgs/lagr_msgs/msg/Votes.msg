# One arbiter cycle: every controller's votes and vetoes over the actions,
# their sum and the choice (the paper's Fig. 4).
std_msgs/Header header
float32[] angles
string[] controllers
# len(controllers) * len(angles), controller-major
float32[] votes
bool[] vetoes
float32[] total
bool[] vetoed
int32 chosen
float32 plan_direction
bool plan_vetoed
