# Binocular visual space coordinates V = (gamma, theta, delta) of the tip marker and of the
# target (paper eq. 1-2): gamma is the vergence, theta the horizontal and delta the vertical
# viewing direction. Angles positive as in docs/model.md and the paper's eq. 4: theta to the
# right, delta UPWARD (a point below the eyes has delta < 0).
std_msgs/Header header   # stamp: the stamp of the image pair the coordinates come from

float64[3] tip           # V of the tip marker (gamma, theta, delta) [rad]
bool tip_valid           # false when the tip was not found in both images
float64[3] target        # V_d of the target (gamma, theta, delta) [rad]
bool target_valid        # false when the target was not found in both images

float64[3] camera_angles # (alpha_L, alpha_R, alpha_D) used, after any injected bias [rad]:
                         # pans positive to the right, tilt positive up. binocular_space reads
                         # them as the camera joints' positions (docs/model.md, "Frames, units,
                         # signs": the tilt joint's position is alpha_D when its URDF axis
                         # turns the cameras up for positive angles)
float64 tip_confidence   # how sure blob_tracker is of the tip: the smaller of StereoFeatures'
                         # tip_confidence (left, right), 0..1; 0 when tip_valid is false
float64 target_confidence  # the same for the target
string tip_detail        # why tip_valid is false or the tip unsure: blob_tracker's reason, after
                         # binocular_space's ("binocular_space: ...") when it could not compute V
                         # (a rejected input, old camera angles); empty when fine
string target_detail     # the same for the target
