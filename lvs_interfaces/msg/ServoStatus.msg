# State of the linear visual servo u = -lambda R(j3) (V - V_d), published at every step.
std_msgs/Header header   # stamp: time of the control step

uint8 WAITING=0              # no complete input received yet
uint8 RUNNING=1              # servoing
uint8 CONVERGED=2            # |V - V_d| stayed under the threshold for the hold time, the features sure
uint8 HALTED_FEATURE_LOST=3  # tip or target not seen in both images: zero command
uint8 HALTED_STALE_INPUT=4   # newest input older than the stale timeout: zero command
uint8 HALTED_NOT_FINITE=5    # NaN or Inf in an input: zero command
uint8 HALTED_LIMIT=6         # j3 outside the fitted table's range: zero command
uint8 HALTED_NO_PROGRESS=7   # the error does not fall, or the saturated command oscillates: zero command
uint8 HALTED_ESTOP=8         # the emergency stop (lvs/estop) is pressed: zero command
uint8 HALTED_COMMAND_CONFLICT=9  # another writer of the leg's commands, or a second bridge: zero command
uint8 state

string state_name            # the constant's name, for humans and logs
float64[3] error             # V - V_d (gamma, theta, delta) [rad], delta positive upward
float64 error_norm           # Euclidean norm of error [rad]
float64 gain                 # lambda [1/s]
float64 j3                   # redundant hip joint angle the matrix R(j3) was taken at [rad]
float64[3] command           # commanded joint velocities of j0, j1, j2 after saturation [rad/s]
string detail                # why the state was entered; while RUNNING empty, or why an error under
                             # the threshold is not converged (a feature below min_converge_confidence)
