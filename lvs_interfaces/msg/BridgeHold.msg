# Why hoap1_bridge holds the leg (executes no command), or that it does not: published latched
# on lvs/bridge_hold whenever it changes; lvs_controller halts with it.
std_msgs/Header header       # stamp: when the bridge's hold changed (its time)

uint8 NONE=0                 # commands are executed
uint8 ESTOP=1                # the emergency stop is pressed, or released and ~/reset not yet called
uint8 DISARMED=2             # a ros2_control bridge not enabled yet (~/enable with data: true)
uint8 COMMAND_CONFLICT=3     # another writer of the leg's commands, or a second joint_states publisher
uint8 reason

string detail                # what holds the leg and what to do, for humans and logs ("" with NONE)
