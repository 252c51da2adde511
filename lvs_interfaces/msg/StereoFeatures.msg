# Image points of the yellow tip marker and the red target in the left and right images,
# as found by blob_tracker. The order of each 4-vector is the paper's I = (X^L, X^R, Y^L, Y^R)
# of eq. 6, but in raw pixel coordinates: u to the right, v down, origin at the centre of the
# top-left pixel (sensor_msgs/CameraInfo convention). binocular_space subtracts the principal
# point (cx, cy) from CameraInfo.
std_msgs/Header header   # stamp: the stamp of the stereo image pair the points were found in

float64[4] tip           # (u_left, u_right, v_left, v_right) of the tip marker centroid [px]
bool[2] tip_found        # (left, right): marker blob found in that image
float64[2] tip_area      # (left, right) blob area [px^2]; 0 when not found

float64[4] target        # (u_left, u_right, v_left, v_right) of the target centroid [px]
bool[2] target_found     # (left, right)
float64[2] target_area   # (left, right) blob area [px^2]

float64[2] tip_confidence     # (left, right) how sure the tracker is that this is the marker, 0..1
                              # (0 when not found)
float64[2] target_confidence  # (left, right) the same for the target
string tip_detail             # why the tip is lost or unsure ("ambiguous: 2 spheres ..."); empty when fine
string target_detail          # the same for the target
