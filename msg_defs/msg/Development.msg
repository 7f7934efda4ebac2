# Progress of a development (mns develop): what the robot has experienced so far and how
# well it recognises the demonstrator's grasps from its mirror activity.

std_msgs/Header header
uint32 grasps               # own grasps experienced
uint32 grasps_planned       # of the development
float32 seconds             # wall time since it started
float32 f5_qe               # F5's quantisation error on the latest own grasp (NaN before any)
float32 stsp_qe             # STSp's, on the latest own grasp's four views
float32 bal_pat_succ_b      # BAL's pattern success, backward, on the latest grasp's pairs
uint16[] perspectives       # the latest probe round's perspectives, degrees
float32[] recognition       # per perspective: share of its probes recognised from the mirror code
