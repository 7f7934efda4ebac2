# The grasp type recognised from what the robot saw, with a score per grasp type.

uint8 GRASP_POWER = 0
uint8 GRASP_SIDE = 1
uint8 GRASP_PRECISION = 2

string SOURCE_MIRROR = "mirror"   # read from the mirror code /f5/mirror (BAL backward)
string SOURCE_STSA = "stsa"       # read from the view-invariant STSa code

std_msgs/Header header      # stamp: simulation time of the code it was read from
uint32 sequence_id          # the observed sequence
uint32 step                 # step of the code it was read from
bool final                  # true when read from the sequence's final code
uint16 perspective          # viewing angle of the observed sequence, degrees
string source               # one of the SOURCE_* constants
uint8 grasp                 # the recognised grasp type: argmax of scores
float32[] scores            # one score per grasp type, indexed by GRASP_*; in [0, 1], sum 1
uint32 missing_steps        # as the code it was read from: > 0 when inputs of it were lost
